// `stmc data build --mocap DIR --out DIR`: the training set from motion capture (docs/data.md).
// `stmc data check --mocap DIR`: the same conversion without writing; prints the label sanity
// and retarget quality tables.
#include <unistd.h>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

#include "command.h"
#include "core/file_util.h"
#include "data/bvh_source.h"
#include "data/dataset_builder.h"
#include "motion/rest_pose.h"
#include "probe/probe_suite.h"
#include "stmc/error.h"

namespace {

using Clock = std::chrono::steady_clock;

// A one-line progress bar on stderr, redrawn at most 10 times a second.
class ProgressBar {
 public:
  void operator()(int done, int total, const std::string& current) {
    const auto now = Clock::now();
    if (done < total && now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    const double secs = std::chrono::duration<double>(now - start_).count();
    const double frac = total > 0 ? static_cast<double>(done) / total : 1.0;
    const int width = 30, fill = static_cast<int>(frac * width);
    std::string bar(static_cast<size_t>(fill), '=');
    bar += std::string(static_cast<size_t>(width - fill), ' ');
    const double eta = done > 0 ? secs / done * (total - done) : 0;
    std::fprintf(stderr, "\r[%s] %5d/%d %3.0f%%  eta %3.0fs  %-48.48s", bar.c_str(), done, total,
                 100 * frac, eta, current.c_str());
    if (done >= total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }

 private:
  Clock::time_point start_ = Clock::now();
  Clock::time_point last_{};
};

struct DataArgs {
  std::string mocap, out, glove, vocab_texts;
  int captions = 6;
  bool no_mirror = false;
  std::string reverse = "none";
  double val = 0.05, test = 0.05;
  uint64_t seed = 1;
  int limit = 0;
  int vocab_top = 20000;
  double stylized_weight = 0.5;
  double pad_short = 0;
  bool probes = false;
};

// Lines of a text file; "text # body part # ..." keeps the text (the MTT texts.txt format).
std::vector<std::string> read_texts(const std::string& path) {
  std::vector<std::string> v;
  std::istringstream in(stmc::core::read_file(path));
  std::string line;
  while (std::getline(in, line)) {
    line = line.substr(0, line.find('#'));
    if (line.find_first_not_of(" \t\r") != std::string::npos) v.push_back(line);
  }
  return v;
}

int run(const DataArgs& a, bool write) {
  if (a.captions < 1) stmc::throw_invalid("--captions must be at least 1");
  if (a.val < 0 || a.test < 0 || a.val + a.test >= 1)
    stmc::throw_invalid("--val and --test must be fractions with val + test < 1");
  auto scan = stmc::data::scan_mocap_dir(a.mocap);
  if (a.limit > 0) {  // at most `limit` clips per source, spread over its clips
    std::map<std::string, std::vector<stmc::data::ClipSource>> by_source;
    for (auto& c : scan.clips) by_source[c.source].push_back(c);
    scan.clips.clear();
    for (auto& [s, v] : by_source) {
      const size_t limit = static_cast<size_t>(a.limit);
      const size_t step = std::max<size_t>(1, v.size() / limit);
      for (size_t i = 0, taken = 0; i < v.size() && taken < limit; i += step, ++taken)
        scan.clips.push_back(v[i]);
    }
  }
  for (const auto& n : scan.notes) std::fprintf(stderr, "note: %s\n", n.c_str());
  stmc::data::DatasetBuildOptions o;
  o.out_dir = write ? a.out : "";
  o.rest_joints = stmc::motion::rest_joints_from_lengths(stmc::motion::default_bone_lengths());
  o.captions_per_clip = a.captions;
  o.mirror = !a.no_mirror;
  o.reverse_actions.clear();
  if (a.reverse != "none") {
    std::istringstream in(a.reverse);
    std::string pair;
    while (std::getline(in, pair, ',')) {
      const auto eq = pair.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == pair.size())
        stmc::throw_invalid("--reverse: '" + pair +
                            "' is not ACTION=ACTION (e.g. walk=walk_backwards), or 'none'");
      o.reverse_actions[pair.substr(0, eq)] = pair.substr(eq + 1);
    }
  }
  if (!(a.stylized_weight >= 0)) stmc::throw_invalid("--stylized-weight must be a number >= 0");
  o.stylized_weight = a.stylized_weight;
  if (!(a.pad_short >= 0 && a.pad_short <= 30))
    stmc::throw_invalid("--pad-short must be a number of seconds in 0..30 (0 = off)");
  o.pad_short_seconds = a.pad_short;
  o.val_fraction = a.val;
  o.test_fraction = a.test;
  o.seed = a.seed;
  o.glove_path = a.glove;
  o.vocab_top_words = a.vocab_top;
  if (!a.vocab_texts.empty()) o.vocab_texts = read_texts(a.vocab_texts);
  // --probes: the new-action probes on the source clips themselves (docs/probes.md).
  struct ProbeTally {
    int clips = 0, passed = 0;
  };
  std::map<std::string, ProbeTally> tally;  // "action / source"
  if (a.probes)
    o.on_clip = [&](const stmc::data::ClipSource& c, const stmc::data::ClipLabel& l,
                    const stmc::Motion& m) {
      for (const auto& act : l.actions) {
        const auto* spec = stmc::probe::new_action_probe(act.action);
        if (!spec) continue;
        auto& t = tally[spec->name + " / " + c.source];
        ++t.clips;
        t.passed += stmc::probe::judge_samples(*spec, {m}).pass;
      }
    };
  const auto t0 = Clock::now();
  ProgressBar bar;
  const auto sum = stmc::data::build_dataset(
      scan.clips, o, stmc::data::ClipLoader([](const stmc::data::ClipSource& c) {
        return stmc::data::load_clip_motion(c, 20.0);
      }),
      [&](int d, int t, const std::string& id) { bar(d, t, id); });
  const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
  std::printf("%s", stmc::data::format_summary(sum).c_str());
  for (const auto& n : sum.notes) std::printf("note: %s\n", n.c_str());
  if (a.probes) {
    std::printf("\nnew-action probes on the retargeted source clips\n");
    std::printf("| probe / source | clips | pass |\n|---|---|---|\n");
    for (const auto& [k, t] : tally)
      std::printf("| %s | %d | %d |\n", k.c_str(), t.clips, t.passed);
  }
  std::printf("%s in %.1f s%s\n", write ? "built" : "checked", secs,
              write ? (" -> " + a.out).c_str() : "");
  return stmc::app::kExitOk;
}

STMC_REGISTER_COMMAND(
    "data", "Build or check the training set from motion capture", [](CLI::App* sub) {
      auto args = std::make_shared<DataArgs>();
      sub->require_subcommand(1);
      auto add_common = [args](CLI::App* c) {
        c->add_option("--mocap", args->mocap, "folder with the extracted sources (docs/data.md)")
            ->required()
            ->check(CLI::ExistingDirectory);
        c->add_option("--captions", args->captions, "captions per clip")->capture_default_str();
        c->add_option("--limit", args->limit, "at most N clips per source (quick runs)");
        c->add_option("--seed", args->seed, "caption seed")->capture_default_str();
      };
      CLI::App* build =
          sub->add_subcommand("build", "Convert, caption, split and write the dataset");
      add_common(build);
      build->add_option("--out", args->out, "output folder")->required();
      build
          ->add_option("--glove", args->glove,
                       "GloVe file (.txt or .txt.xz): write vocab.safetensors")
          ->check(CLI::ExistingFile);
      build
          ->add_option(
              "--vocab-texts", args->vocab_texts,
              "more texts (one per line, '#' starts a comment) whose words the vocabulary keeps")
          ->check(CLI::ExistingFile);
      build->add_option("--vocab-top", args->vocab_top, "most frequent GloVe words kept")
          ->capture_default_str();
      build->add_flag("--no-mirror", args->no_mirror, "no mirrored copies");
      build
          ->add_option(
              "--reverse", args->reverse,
              "time-reversed copies: ACTION=ACTION[,...] (a clip of the first action, "
              "played backwards, captioned as the second; e.g. walk=walk_backwards), or 'none'")
          ->capture_default_str();
      build
          ->add_option("--stylized-weight", args->stylized_weight,
                       "sampling weight of artist-keyframed clips (Quaternius, KayKit) relative "
                       "to captured ones, written to index.json for the trainer")
          ->capture_default_str();
      build
          ->add_option("--pad-short", args->pad_short,
                       "hold the still first/last frame of clips shorter than S seconds until "
                       "they last S (0 = off; docs/data.md, \"Short clips\")")
          ->capture_default_str();
      build->add_option("--val", args->val, "validation fraction of source clips")
          ->capture_default_str();
      build->add_option("--test", args->test, "test fraction of source clips")
          ->capture_default_str();
      CLI::App* check =
          sub->add_subcommand("check", "Convert without writing; print quality tables");
      add_common(check);
      check->add_flag("--probes", args->probes,
                      "judge the new-action probes (kick, punch, clap, ...) on the source clips");
      return [args, build]() -> int { return run(*args, /*write=*/build->parsed()); };
    });

}  // namespace
