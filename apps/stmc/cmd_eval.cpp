// `stmc eval ...`: the MTT-style evaluation (docs/results.md).
//   make-benchmark  atomic-text coverage, ground-truth test clips, the MTT recipe's timelines
//   train           the text–motion evaluator (TMR-like) on the training split     [libtorch]
//   retrieval       the evaluator's own retrieval on the held-out test clips       [libtorch]
//   run             every timeline with every method, the paper-style table        [libtorch]
#include <cstdio>
#include <filesystem>
#include <memory>

#include "command.h"
#include "eval/benchmark.h"
#include "stmc/error.h"
#ifdef STMC_WITH_TORCH
#include "eval_torch_commands.h"
#endif

namespace {

namespace fs = std::filesystem;

struct MakeBenchmarkArgs {
  std::string data, texts, out, timelines, name;
  stmc::eval::MttRecipe recipe;
};

// A path inside the golden folder is recorded as "golden:REL" (read there, never copied).
std::string manifest_timelines_ref(const std::string& timelines, const std::string& manifest) {
  const fs::path mdir = fs::absolute(fs::path(manifest).parent_path());
  const fs::path golden = fs::weakly_canonical(stmc::eval::golden_dir_for(mdir.string()));
  const fs::path t = fs::weakly_canonical(timelines);
  const std::string gs = golden.string() + "/";
  if (t.string().rfind(gs, 0) == 0) return "golden:" + t.string().substr(gs.size());
  return fs::relative(t, mdir).string();
}

int make_benchmark(const MakeBenchmarkArgs& a) {
  using namespace stmc;
  const std::vector<eval::AtomicText> atomic = eval::read_atomic_texts(a.texts);
  const data::ClipIndex index = data::ClipIndex::load(a.data);
  eval::Benchmark b;
  b.name = a.name.empty() ? fs::path(a.out).stem().string() : a.name;
  b.dataset =
      fs::path(a.data).filename().string() + " (" + std::to_string(index.clips.size()) + " clips)";
  for (auto& c : eval::text_coverage(index, atomic))
    (c.covered() ? b.texts : b.uncovered).push_back(std::move(c));
  if (b.texts.size() < 3)
    throw_invalid("make-benchmark: only " + std::to_string(b.texts.size()) + " atomic texts of " +
                  a.texts + " have test clips in " + a.data);
  if (a.timelines.empty()) {
    std::vector<eval::AtomicText> covered;
    for (const auto& c : b.texts) covered.push_back(c.text);
    const std::vector<Timeline> tls = eval::sample_mtt_timelines(covered, a.recipe);
    const fs::path txt = fs::path(a.out).replace_extension(".txt");
    write_timelines_file(txt.string(), tls, TimelineFormat::kText);
    b.timelines = txt.filename().string();
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "{\"count\": %d, \"seed\": %llu, \"mean_s\": %g, \"std_s\": %g, \"max_s\": %g, "
                  "\"min_s\": %g, \"placement_weights\": [2, 2, 2, 1], \"text_weights\": "
                  "\"legs 3, other parts 1\"}",
                  a.recipe.count, static_cast<unsigned long long>(a.recipe.seed), a.recipe.mean_s,
                  a.recipe.std_s, a.recipe.max_s, a.recipe.min_s);
    b.recipe_json = buf;
    std::printf("%zu timelines -> %s\n", tls.size(), txt.string().c_str());
  } else {
    read_timelines_file(a.timelines, TimelineFormat::kText);  // validate before writing
    b.timelines = manifest_timelines_ref(a.timelines, a.out);
  }
  b.save(a.out);
  std::printf("%zu atomic texts covered, %zu not covered -> %s\n", b.texts.size(),
              b.uncovered.size(), a.out.c_str());
  for (const auto& c : b.texts)
    std::printf("  %-40s %-22s %3zu test clips\n", c.text.text.c_str(), c.action_key.c_str(),
                c.ground_truth.size());
  for (const auto& c : b.uncovered)
    std::printf("  not covered: %-40s (%s)\n", c.text.text.c_str(), c.reason().c_str());
  return stmc::app::kExitOk;
}

STMC_REGISTER_COMMAND(
    "eval", "MTT-style evaluation: benchmarks, the evaluator, the paper's table",
    [](CLI::App* sub) {
      sub->require_subcommand(1);
      auto mb = std::make_shared<MakeBenchmarkArgs>();
      CLI::App* make = sub->add_subcommand(
          "make-benchmark",
          "Atomic-text coverage and ground truth from a dataset; MTT-recipe timelines");
      make->add_option("--data", mb->data, "dataset folder written by `stmc data build`")
          ->required()
          ->check(CLI::ExistingDirectory);
      make->add_option("--texts", mb->texts, "atomic texts (`text # bp # ...`, MTT texts.txt)")
          ->required()
          ->check(CLI::ExistingFile);
      make->add_option("--out", mb->out,
                       "manifest to write (JSON); sampled timelines go to "
                       "the same name with .txt")
          ->required();
      make->add_option("--timelines", mb->timelines,
                       "use this timelines file (e.g. the paper's MTT.txt) instead of sampling; "
                       "it is referenced by path, not copied")
          ->check(CLI::ExistingFile);
      make->add_option("--name", mb->name, "benchmark name (default: the manifest's stem)");
      make->add_option("--count", mb->recipe.count, "timelines to sample")->capture_default_str();
      make->add_option("--seed", mb->recipe.seed, "sampling seed")->capture_default_str();
      std::function<int()> torch_action;
#ifdef STMC_WITH_TORCH
      torch_action = stmc::app::add_torch_eval_commands(sub);
#endif
      return [mb, make, torch_action]() -> int {
        if (make->parsed()) return make_benchmark(*mb);
        if (torch_action) return torch_action();
        stmc::throw_invalid("eval: this build has no libtorch (only make-benchmark)");
      };
    });

}  // namespace
