// `stmc generate TIMELINE -o OUT [-o OUT2 ...]`: a motion from a timeline file with a model
// (include/stmc/engine.h). Output formats from the extensions (.bvh .npz .json .glb). Everything is
// checked before the first denoising step (exit 2, nothing written); outputs are written all
// or nothing once sampling is done. Progress on stderr, a one-line summary on stdout.
#ifdef STMC_WITH_TORCH

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli_generation.h"
#include "cli_timeline.h"
#include "command.h"
#include "core/file_util.h"
#include "eval/motion_diagnostics.h"
#include "evaluator/prompt_scores.h"
#include "progress_bar.h"
#include "stmc/engine.h"
#include "stmc/error.h"
#include "stmc/motion_files.h"
#include "stmc/shipped_models.h"
#include "stmc/timeline.h"

namespace {

using namespace stmc;

struct GenerateCliOptions {
  std::string timeline;
  std::vector<std::string> outputs;
  app::ModelCliOptions files;
  app::SamplingCliOptions sampling = [] {
    app::SamplingCliOptions s;
    s.mode = "stmc";  // named in the summary line
    return s;
  }();
  uint64_t seed = 0;
  int threads = 1;
  int index = -1;
  bool quiet = false;
  std::string report;      // --report FILE.json: the result's diagnostics
  std::string edit;        // --edit BASE: the motion to edit (docs/editing.md)
  std::string regenerate;  // --regenerate WINDOWS
  double edit_margin = 0.5;
  std::string waypoint_method;  // empty: reconstruction
  std::string precision = "fp32";
};

// The constraints' outcome as JSON (the report) and as one line (stdout).
nlohmann::json constraints_json(const ConstraintReport& c) {
  nlohmann::json spans = nlohmann::json::array();
  for (const FrameSpan& s : c.regenerated) spans.push_back({s.start, s.end});
  return {{"regenerated_frames", spans},
          {"closure_m", c.closure_m},
          {"closure_heading_rad", c.closure_heading_rad},
          {"keyframe_error_m", c.keyframe_error_m},
          {"waypoint_error_m", c.waypoint_error_m}};
}

std::string constraints_line(const ConstraintReport& c) {
  std::string out;
  char buf[96];
  const auto worst = [](const std::vector<double>& v) {
    double w = 0;
    for (double x : v) w = std::max(w, x);
    return w;
  };
  if (!c.regenerated.empty()) {
    std::snprintf(buf, sizeof buf, "%zu window(s) regenerated, root closure <= %.1f cm / %.1f deg",
                  c.regenerated.size(), 100 * worst(c.closure_m),
                  worst(c.closure_heading_rad) * 57.29577951308232);
    out += buf;
  }
  if (!c.keyframe_error_m.empty()) {
    std::snprintf(buf, sizeof buf, "%s%zu keyframe(s), error <= %.1f cm", out.empty() ? "" : "; ",
                  c.keyframe_error_m.size(), 100 * worst(c.keyframe_error_m));
    out += buf;
  }
  if (!c.waypoint_error_m.empty()) {
    std::snprintf(buf, sizeof buf, "%s%zu waypoint(s), error <= %.1f cm", out.empty() ? "" : "; ",
                  c.waypoint_error_m.size(), 100 * worst(c.waypoint_error_m));
    out += buf;
  }
  return out;
}

int run_generate(const GenerateCliOptions& o) {
  check_output_paths(o.outputs);
  if (!o.report.empty()) {
    if (core::file_extension(o.report) != "json")
      throw_invalid("--report " + o.report + ": the report is JSON (give a .json path)");
    std::vector<std::string> all = o.outputs;
    all.push_back(o.report);
    check_output_paths(all);  // its folder exists, and it is none of the outputs
  }
  const std::string model = o.files.model.empty() ? default_generator_model() : o.files.model;
  GenerateOptions g;
  app::apply_sampling(o.sampling, g);
  g.seed = o.seed;
  g.threads = o.threads;
  g.precision = parse_precision(o.precision);
  g.edit_margin_s = o.edit_margin;  // checked by the engine, with or without --edit
  if (!o.waypoint_method.empty()) g.waypoint_method = parse_waypoint_method(o.waypoint_method);
  Timeline tl = app::pick_timeline(o.timeline, o.index);
  app::fill_body_parts(tl, o.files.bodyparts_model);
  if (!o.edit.empty()) {
    g.edit_base = std::make_shared<const Motion>(load_motion_file(o.edit));
    g.regenerate = parse_edit_windows(o.regenerate, tl);
  } else if (!o.regenerate.empty()) {
    throw_invalid("--regenerate needs --edit BASE (the motion to edit)");
  }
  Engine engine = Engine::load(model, o.files.text_table);
  for (const auto& w : engine.text_warnings(tl)) std::fprintf(stderr, "warning: %s\n", w.c_str());
  const Plan plan = engine.plan(tl, g);  // the options and the timeline, before any step
  app::ProgressBar bar;
  if (!o.quiet) g.progress = [&bar](int step, int total) { bar.update(step, total); };
  GenerateStats stats;
  const Motion m = engine.sample(plan, g, &stats);
  eval::MotionDiagnostics diag =
      eval::diagnose_motion(m, tl, stats.cleanup.empty() ? nullptr : &stats.cleanup.front());
  // Each prompt's evaluator score as a percentile (docs/cleanup.md), when the shipped evaluator
  // and its calibration are at hand.
  std::string problem;
  if (const auto scorer = evaluator::load_shipped_prompt_scorer(&problem)) {
    try {
      scorer->score(m, tl, diag);
    } catch (const std::exception& e) {
      problem = e.what();
    }
  }
  if (!problem.empty()) std::fprintf(stderr, "warning: no prompt scores: %s\n", problem.c_str());
  // The report goes in the same all-or-nothing group as the motion files.
  const auto report = [&](const MotionWriteResult& written) {
    nlohmann::json rep = {{"timeline", o.timeline},
                          {"model", model},
                          {"mode", o.sampling.mode},
                          {"seed", o.seed},
                          {"frames", m.n_frames},
                          {"fps", m.fps},
                          {"outputs", o.outputs},
                          {"warnings", written.warnings},
                          {"summary", eval::diagnostics_summary(diag)},
                          {"diagnostics", eval::diagnostics_json(diag)}};
    if (!stats.constraints.empty() && (tl.has_constraints() || g.edit_base))
      rep["constraints"] = constraints_json(stats.constraints.front());
    return rep.dump(1) + "\n";
  };
  // An edit is written on its base's skeleton: its kept frames come out as the base's.
  const auto result = save_motion_files(m, o.outputs, o.report, report, g.edit_base.get());
  for (const auto& w : result.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  std::printf(
      "generated %d frames (%.2f s at %g fps), %s, %s, %s, %d steps, %s, in %.2f s -> %zu "
      "file(s)\n",
      m.n_frames, m.n_frames / m.fps, m.fps, o.sampling.mode.c_str(),
      app::describe_sampler(o.sampling.sampler, o.sampling.switch_t, engine).c_str(),
      app::describe_context(o.sampling.context, engine).c_str(), stats.steps,
      app::describe_guidance(o.sampling.guidance, engine).c_str(), stats.wall_s, o.outputs.size());
  std::printf("diagnostics: %s\n", eval::diagnostics_summary(diag).c_str());
  if (!stats.constraints.empty()) {
    const std::string line = constraints_line(stats.constraints.front());
    if (!line.empty()) std::printf("constraints: %s\n", line.c_str());
  }
  return app::kExitOk;
}

STMC_REGISTER_COMMAND(
    "generate", "Generate a motion from a timeline with a diffusion model", [](CLI::App* sub) {
      auto o = std::make_shared<GenerateCliOptions>();
      sub->add_option("timeline", o->timeline, "Timeline file (text or JSON format)")->required();
      sub->add_option("-o,--output", o->outputs,
                      "Output file(s); format from the extension: .bvh .npz .json .glb")
          ->required();
      app::add_model_options(sub, o->files);
      app::add_sampling_options(sub, o->sampling);
      sub->add_option("--seed", o->seed, "Random seed: the same seed gives the same motion");
      sub->add_option("--threads", o->threads, "CPU threads for the model (1)")
          ->check(CLI::Range(0, 256));
      sub->add_option("--index", o->index, "Which timeline of the file (0-based)");
      sub->add_flag("-q,--quiet", o->quiet, "No progress bar");
      sub->add_option("--report", o->report,
                      "Write the result's diagnostics (foot skating, floor penetration, seams, "
                      "clean-up; docs/cleanup.md) to this .json file");
      sub->add_option("--edit", o->edit,
                      "Edit this motion (.npz/.json/.bvh written by stmc): keep it outside the "
                      "--regenerate windows, exactly (docs/editing.md)");
      sub->add_option("--regenerate", o->regenerate,
                      "With --edit: what to regenerate, comma separated: START-END seconds "
                      "(2.5-4.0) or TRACK:INTERVAL indices (1:0)");
      sub->add_option("--waypoint-method", o->waypoint_method,
                      "How root waypoints are met (docs/editing.md): reconstruction (default; "
                      "the state guided through the denoiser so the legs follow the path, then "
                      "the projection: exact, least foot skating, ~2.5x the time), projection "
                      "(the least change of the root velocities that reaches them, exact) or "
                      "gradient (autograd steps on the waypoint loss)");
      sub->add_option("--precision", o->precision,
                      "The denoiser's GEMMs: fp32 (default) or bf16 (bfloat16 products with "
                      "float32 accumulation, faster; needs a CPU with AVX512-BF16 or AMX; "
                      "docs/performance.md)");
      sub->add_option("--edit-margin", o->edit_margin,
                      "With --edit: seconds inside each window over which the base's hold fades "
                      "(0.5; 0 to 10)");
      return [o] { return run_generate(*o); };
    });

}  // namespace

#endif  // STMC_WITH_TORCH
