// `stmc probe [--model FILE]`: the motion probes (docs/probes.md): generates every probe's
// timeline with several seeds in one batch, judges the motions with physical checks and prints a
// pass/fail table (Markdown). `--reference-data DIR` judges held-out motion capture instead
// (the test clips of a `stmc data build` folder): the realism values of real motion, for scale.
// Exit status: 0 when every probe passes (thin-data probes may fail), 1 otherwise.
#ifdef STMC_WITH_TORCH

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli_generation.h"
#include "command.h"
#include "core/file_util.h"
#include "data/clip_index.h"
#include "io/safetensors.h"
#include "motion/smplrifke.h"
#include "probe/composition_probes.h"
#include "probe/probe_suite.h"
#include "progress_bar.h"
#include "stmc/engine.h"
#include "stmc/error.h"
#include "stmc/motion_files.h"
#include "stmc/shipped_models.h"
#include "stmc/timeline.h"

namespace {

using namespace stmc;
using probe::ProbeResult;

struct ProbeCliOptions {
  std::string model;
  int seeds = 3;
  uint64_t seed = 1;
  std::string sampler;          // empty: the model's
  std::optional<int> switch_t;  // unset: the model's
  std::string context;          // empty: the model's
  bool cleanup = false;         // probes measure the model: the motions as decoded unless --cleanup
  std::string skeleton;
  int steps = 0;
  std::optional<double> guidance;  // unset: the model's
  int threads = 1;
  std::vector<std::string> only;
  std::string suite = "main";
  std::string json_out, save_dir, reference_data;
  int reference_clips = 200;
  bool quiet = false;
};

std::string fmt(double v) {
  char buf[32];
  if (std::fabs(v - std::round(v)) < 1e-9 && std::fabs(v) < 1e6)
    std::snprintf(buf, sizeof buf, "%.0f", v);
  else
    std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

void print_table(const std::vector<ProbeResult>& results) {
  std::printf("| probe | check | median | p90 | threshold | samples passing | verdict |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const ProbeResult& r : results) {
    for (size_t i = 0; i < r.median_checks.size(); ++i) {
      const auto& c = r.median_checks[i];
      const std::string verdict = i == 0 ? (r.pass         ? "PASS"
                                            : r.new_action ? "FAIL (new action, expected)"
                                            : r.thin_data  ? "FAIL (thin data)"
                                                           : "FAIL")
                                         : "";
      std::string passing = std::to_string(c.samples_passed) + "/" + std::to_string(r.samples);
      if (i == 0 && r.median_checks.size() > 1)
        passing += " (all checks " + std::to_string(r.samples_passed) + ")";
      std::printf("| %s | %s | %s | %s | %s %s | %s | %s |\n", i == 0 ? r.name.c_str() : "",
                  c.measure.c_str(), fmt(c.value).c_str(), fmt(c.p90).c_str(), c.op.c_str(),
                  fmt(c.threshold).c_str(), passing.c_str(), verdict.c_str());
    }
  }
}

nlohmann::json to_json(const std::vector<ProbeResult>& results) {
  nlohmann::json out = nlohmann::json::array();
  for (const ProbeResult& r : results) {
    nlohmann::json checks = nlohmann::json::array();
    for (const auto& c : r.median_checks)
      checks.push_back({{"measure", c.measure},
                        {"median", c.value},
                        {"p90", c.p90},
                        {"samples_passed", c.samples_passed},
                        {"op", c.op},
                        {"threshold", c.threshold},
                        {"pass", c.pass}});
    out.push_back({{"probe", r.name},
                   {"thin_data", r.thin_data},
                   {"new_action", r.new_action},
                   {"samples", r.samples},
                   {"samples_passed", r.samples_passed},
                   {"pass", r.pass},
                   {"checks", checks}});
  }
  return out;
}

bool selected(const ProbeCliOptions& o, const std::string& name) {
  if (o.only.empty()) return true;
  for (const auto& s : o.only)
    if (name.find(s) != std::string::npos) return true;
  return false;
}

// Realism of held-out motion capture: the test clips (not mirrored, not time-reversed) of a
// dataset folder.
std::vector<probe::NamedMotions> reference_motions(const ProbeCliOptions& o) {
  const std::string dir = o.reference_data;
  const data::ClipIndex index = data::ClipIndex::load(dir);
  const data::FeatureStore fs = data::FeatureStore::load(dir);
  probe::NamedMotions nm{"motion capture (test clips)", {}};
  for (const data::IndexedClip& c : index.clips) {
    if (c.split != "test" || c.mirrored || c.reversed || c.n_frames < 20) continue;
    data::check_clip_rows(c, fs.n_rows(), dir);
    nm.motions.push_back(motion::smplrifke::decode_motion(fs.row(c.offset), c.n_frames));
    if (static_cast<int>(nm.motions.size()) >= o.reference_clips) break;
  }
  if (nm.motions.empty()) throw_invalid(dir + ": no test clips in index.json");
  return {nm};
}

int run_probe(const ProbeCliOptions& o) {
  if (o.seeds < 1) throw_invalid("--seeds must be >= 1");
  std::vector<ProbeResult> results;
  std::vector<probe::NamedMotions> all;
  std::vector<probe::HeldCount> held;
  if (!o.reference_data.empty()) {
    all = reference_motions(o);
    std::printf("reference: %zu held-out motion-capture clips of %s\n\n", all[0].motions.size(),
                o.reference_data.c_str());
  } else {
    const std::string model = o.model.empty() ? default_generator_model() : o.model;
    // What to generate: the main suite (STMC, the engine's default mode) and/or the composition
    // suite (each probe with its own mode); one batch per mode.
    struct Job {
      const probe::ProbeSpec* spec;
      GenerationMode mode;
      const probe::CompositionProbe* composition;  // null for the main suite
    };
    std::vector<Job> jobs;
    if (o.suite != "main" && o.suite != "compose" && o.suite != "all")
      throw_invalid("--suite must be main, compose or all (got '" + o.suite + "')");
    if (o.suite != "compose")
      for (const auto& spec : probe::probe_suite())
        if (selected(o, spec.name)) jobs.push_back({&spec, GenerationMode::kStmc, nullptr});
    if (o.suite != "main")
      for (const auto& c : probe::composition_suite())
        if (selected(o, c.spec.name)) jobs.push_back({&c.spec, c.mode, &c});
    if (jobs.empty()) throw_invalid("--only matches no probe");
    Engine engine = Engine::load(model);
    GenerateOptions g;
    if (!o.sampler.empty()) g.sampler = parse_sampler_kind(o.sampler);
    g.switch_t = o.switch_t;
    if (!o.context.empty()) g.context = parse_crop_context(o.context);
    g.steps = o.steps;
    g.seed = o.seed;
    g.guidance = o.guidance;
    g.threads = o.threads;
    g.cleanup = o.cleanup;
    if (!o.skeleton.empty()) g.cleanup_options.skeleton = parse_skeleton_source(o.skeleton);
    app::ProgressBar bar;
    std::fprintf(stderr, "probe: %zu probes x %d seeds with %s\n", jobs.size(), o.seeds,
                 model.c_str());
    std::vector<std::vector<Motion>> samples(jobs.size());
    double wall = 0;
    int steps = 0;
    // The new-action probes (issue 26) are generated in batches of their own, so the other
    // probes' batches, and so their motions, are what they were before them.
    for (const auto& [mode, new_action] :
         {std::pair{GenerationMode::kStmc, false}, std::pair{GenerationMode::kStmc, true},
          std::pair{GenerationMode::kSinc, false}, std::pair{GenerationMode::kSinc, true}}) {
      std::vector<size_t> idx;
      std::vector<Timeline> batch;
      for (size_t i = 0; i < jobs.size(); ++i) {
        if (jobs[i].mode != mode || jobs[i].spec->new_action != new_action) continue;
        const std::vector<Timeline> tl =
            parse_timelines(jobs[i].spec->timeline, "probe '" + jobs[i].spec->name + "'");
        idx.push_back(i);
        for (int k = 0; k < o.seeds; ++k) batch.push_back(tl.at(0));
      }
      if (batch.empty()) continue;
      g.mode = mode;
      if (!o.quiet) g.progress = [&bar](int step, int total) { bar.update(step, total); };
      GenerateStats stats;
      const std::vector<Motion> motions = engine.generate(batch, g, &stats);
      wall += stats.wall_s;
      steps = stats.steps;
      for (size_t j = 0; j < idx.size(); ++j)
        for (int k = 0; k < o.seeds; ++k)
          samples[idx[j]].push_back(motions[j * static_cast<size_t>(o.seeds) + k]);
    }
    std::printf(
        "model %s, %zu probes x %d samples, %s, %s, %d steps, %s, seed %llu, "
        "generated in %.1f s\n\n",
        model.c_str(), jobs.size(), o.seeds,
        app::describe_sampler(o.sampler, o.switch_t, engine).c_str(),
        app::describe_context(o.context, engine).c_str(), steps,
        app::describe_guidance(o.guidance, engine).c_str(), static_cast<unsigned long long>(o.seed),
        wall);
    std::vector<probe::CompositionProbe> comps;
    std::vector<std::vector<Motion>> comp_samples;
    for (size_t i = 0; i < jobs.size(); ++i) {
      probe::NamedMotions nm{jobs[i].spec->name, samples[i]};
      if (!o.save_dir.empty()) {
        std::string stem = jobs[i].spec->name;
        for (char& ch : stem)
          if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
        for (size_t k = 0; k < nm.motions.size(); ++k) {
          const std::string base = o.save_dir + "/" + stem + "_" + std::to_string(k);
          save_motion_files(nm.motions[k], {base + ".npz", base + ".bvh"});
        }
      }
      results.push_back(probe::judge_samples(*jobs[i].spec, nm.motions));
      if (jobs[i].composition != nullptr) {
        comps.push_back(*jobs[i].composition);
        comp_samples.push_back(nm.motions);
      }
      // Realism and the relations are judged over the earlier probes' motions, as before.
      if (!jobs[i].spec->new_action) all.push_back(std::move(nm));
    }
    held = probe::count_held(comps, comp_samples);
    for (auto& r : probe::judge_relations(all)) results.push_back(std::move(r));
  }
  results.push_back(probe::judge_realism(all));
  print_table(results);
  int failed = 0, thin_failed = 0, new_failed = 0;
  for (const auto& r : results) {
    if (r.pass) continue;
    ++(r.new_action ? new_failed : r.thin_data ? thin_failed : failed);
  }
  std::printf("\n%zu probes: %zu pass, %d fail, %d fail with thin data\n", results.size(),
              results.size() - static_cast<size_t>(failed + thin_failed + new_failed), failed,
              thin_failed);
  if (new_failed)
    std::printf(
        "%d of the new-action probes fail, as expected: the model was never trained on these "
        "actions (issue 26; docs/probes.md)\n",
        new_failed);
  if (!held.empty()) {
    std::printf(
        "\narm action held (wrist above shoulder, and waving, in a majority of samples):\n");
    for (const auto& h : held)
      std::printf("  %s %-5s %d of %d compositions (%.0f%%)\n",
                  h.mode == GenerationMode::kStmc ? "STMC" : "SINC", probe::arm_side_name(h.side),
                  h.held, h.total, h.total ? 100.0 * h.held / h.total : 0.0);
  }
  if (!o.json_out.empty()) {
    nlohmann::json j = to_json(results);
    if (!held.empty()) {
      nlohmann::json hj = nlohmann::json::array();
      for (const auto& h : held)
        hj.push_back({{"mode", h.mode == GenerationMode::kStmc ? "stmc" : "sinc"},
                      {"side", probe::arm_side_name(h.side)},
                      {"held", h.held},
                      {"total", h.total}});
      j = {{"probes", j}, {"arm_action_held", hj}};
    }
    core::write_file_atomic(o.json_out, j.dump(1) + "\n");
  }
  return failed == 0 ? app::kExitOk : app::kExitFailure;
}

STMC_REGISTER_COMMAND(
    "probe", "Physical checks on generated motions (walk, run, turn, wave, ...): pass/fail table",
    [](CLI::App* sub) {
      auto o = std::make_shared<ProbeCliOptions>();
      sub->add_option("--model", o->model,
                      "Model file (default: the shipped models/stmc-small.safetensors)");
      sub->add_option("--seeds", o->seeds, "Samples per probe (3); a probe passes on a majority")
          ->check(CLI::Range(1, 64));
      sub->add_option("--seed", o->seed, "Base random seed (1)");
      app::add_sampler_options(sub, o->sampler, o->switch_t, o->context);
      sub->add_flag("--cleanup", o->cleanup,
                    "Judge the motions after the clean-up generate applies (one skeleton, foot "
                    "contacts; docs/cleanup.md); default: as decoded, to measure the model");
      sub->add_option("--skeleton", o->skeleton, "With --cleanup: rotations (default) or fit")
          ->check(CLI::IsMember({"fit", "rotations"}));
      sub->add_option("--steps", o->steps, "Denoising steps (DDIM)");
      app::add_guidance_option(sub, o->guidance);
      sub->add_option("--threads", o->threads, "CPU threads (1)")->check(CLI::Range(0, 256));
      sub->add_option("--only", o->only, "Run only the probes whose name contains this (repeat)");
      sub->add_option("--suite", o->suite,
                      "main (default: single actions, the README composition, realism), "
                      "compose (arm actions over leg actions and A-then-B pairs, STMC and SINC "
                      "on the same seeds) or all");
      sub->add_option("--json", o->json_out, "Also write the results as JSON");
      sub->add_option("--save", o->save_dir, "Save every generated motion (.npz, .bvh) here");
      sub->add_option("--reference-data", o->reference_data,
                      "Judge the realism of held-out motion capture (a stmc data build folder)");
      sub->add_option("--reference-clips", o->reference_clips, "Test clips to use (200)");
      sub->add_flag("-q,--quiet", o->quiet, "No progress bar");
      return [o] { return run_probe(*o); };
    });

}  // namespace

#endif  // STMC_WITH_TORCH
