// `stmc generate TIMELINE -o OUT [-o OUT2 ...]`, or `stmc generate --batch JOBS.jsonl
// [--distributed]`: a motion from a timeline file with a model
// (include/stmc/engine.h). Output formats from the extensions (.bvh .npz .json .glb). Everything is
// checked before the first denoising step (exit 2, nothing written); outputs are written all
// or nothing once sampling is done. Progress on stderr, a one-line summary on stdout.
#ifdef STMC_WITH_TORCH

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "cli_distributed.h"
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
  std::string batch;  // --batch FILE: many timelines with one model load (docs/distributed.md)
  app::DistArgs dist;
};

// One generation: a timeline of a file, its outputs, its report and its seed.
struct Job {
  std::string timeline;
  int index = -1;
  std::vector<std::string> outputs;
  std::string report;
  uint64_t seed = 0;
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

// The request's options shared by every job (the seed is the job's).
GenerateOptions request_options(const GenerateCliOptions& o) {
  GenerateOptions g;
  app::apply_sampling(o.sampling, g);
  g.seed = o.seed;
  g.threads = o.threads;
  g.precision = parse_precision(o.precision);
  g.edit_margin_s = o.edit_margin;  // checked by the engine, with or without --edit
  if (!o.waypoint_method.empty()) g.waypoint_method = parse_waypoint_method(o.waypoint_method);
  return g;
}

void check_job_paths(const Job& job) {
  check_output_paths(job.outputs);
  if (!job.report.empty()) {
    if (core::file_extension(job.report) != "json")
      throw_invalid("--report " + job.report + ": the report is JSON (give a .json path)");
    std::vector<std::string> all = job.outputs;
    all.push_back(job.report);
    check_output_paths(all);  // its folder exists, and it is none of the outputs
  }
}

// The job's timeline with its body parts filled in.
Timeline job_timeline(const GenerateCliOptions& o, const Job& job) {
  Timeline tl = app::pick_timeline(job.timeline, job.index);
  app::fill_body_parts(tl, o.files.bodyparts_model);
  return tl;
}

// The job's plan: its options (with its seed) and timeline checked, before any step.
Plan job_plan(const Engine& engine, GenerateOptions g, const Job& job, const Timeline& tl) {
  g.seed = job.seed;
  return engine.plan(tl, g);
}

// Generates one job from its plan (job_plan) and writes its files (all or nothing); the summary
// lines on stdout.
void run_job(const GenerateCliOptions& o, Engine& engine, const std::string& model,
             GenerateOptions g, const Job& job, const Timeline& tl, const Plan& plan,
             bool progress) {
  g.seed = job.seed;
  for (const auto& w : engine.text_warnings(tl)) std::fprintf(stderr, "warning: %s\n", w.c_str());
  app::ProgressBar bar;
  if (progress) g.progress = [&bar](int step, int total) { bar.update(step, total); };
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
    nlohmann::json rep = {{"timeline", job.timeline},
                          {"model", model},
                          {"mode", o.sampling.mode},
                          {"seed", job.seed},
                          {"frames", m.n_frames},
                          {"fps", m.fps},
                          {"outputs", job.outputs},
                          {"warnings", written.warnings},
                          {"summary", eval::diagnostics_summary(diag)},
                          {"diagnostics", eval::diagnostics_json(diag)}};
    if (!stats.constraints.empty() && (tl.has_constraints() || g.edit_base))
      rep["constraints"] = constraints_json(stats.constraints.front());
    return rep.dump(1) + "\n";
  };
  // An edit is written on its base's skeleton: its kept frames come out as the base's.
  const auto result = save_motion_files(m, job.outputs, job.report, report, g.edit_base.get());
  for (const auto& w : result.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  std::printf(
      "generated %d frames (%.2f s at %g fps), %s, %s, %s, %d steps, %s, in %.2f s -> %zu "
      "file(s)\n",
      m.n_frames, m.n_frames / m.fps, m.fps, o.sampling.mode.c_str(),
      app::describe_sampler(o.sampling.sampler, o.sampling.switch_t, engine).c_str(),
      app::describe_context(o.sampling.context, engine).c_str(), stats.steps,
      app::describe_guidance(o.sampling.guidance, engine).c_str(), stats.wall_s,
      job.outputs.size());
  std::printf("diagnostics: %s\n", eval::diagnostics_summary(diag).c_str());
  if (!stats.constraints.empty()) {
    const std::string line = constraints_line(stats.constraints.front());
    if (!line.empty()) std::printf("constraints: %s\n", line.c_str());
  }
}

int run_generate(const GenerateCliOptions& o) {
  if (o.timeline.empty()) throw_invalid("generate: give a TIMELINE (or --batch FILE)");
  if (o.outputs.empty()) throw_invalid("generate: give -o OUT (one or more)");
  Job job{o.timeline, o.index, o.outputs, o.report, o.seed};
  check_job_paths(job);
  const std::string model = o.files.model.empty() ? default_generator_model() : o.files.model;
  GenerateOptions g = request_options(o);
  const Timeline tl = job_timeline(o, job);
  if (!o.edit.empty()) {
    g.edit_base = std::make_shared<const Motion>(load_motion_file(o.edit));
    g.regenerate = parse_edit_windows(o.regenerate, tl);
  } else if (!o.regenerate.empty()) {
    throw_invalid("--regenerate needs --edit BASE (the motion to edit)");
  }
  Engine engine = Engine::load(model, o.files.text_table);
  run_job(o, engine, model, g, job, tl, job_plan(engine, g, job, tl), !o.quiet);
  return app::kExitOk;
}

// The jobs of a batch file: JSON Lines, one object per line (blank lines and lines starting
// with # are skipped): {"timeline": PATH, "output": PATH or "outputs": [PATH, ...],
// "index": K, "seed": N, "report": PATH}. Relative paths are the batch file's folder's. The
// seed defaults to --seed plus the job's number (0-based), so each job has its own whoever
// runs it. Errors name the line and the field.
std::vector<Job> read_batch(const std::string& path, uint64_t base_seed) {
  const std::string text = core::read_file(path);
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  const auto resolve = [&](const std::string& p) {
    const std::filesystem::path x(p);
    return (x.is_absolute() || dir.empty() ? x : dir / x).string();
  };
  std::vector<Job> jobs;
  std::set<std::string> seen;
  size_t pos = 0;
  int line_no = 0;
  while (pos <= text.size()) {
    size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) nl = text.size();
    std::string line = text.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::string where = path + " line " + std::to_string(line_no);
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
    } catch (const nlohmann::json::exception& e) {
      throw_invalid(where + ": not a JSON object: " + e.what());
    }
    if (!j.is_object()) throw_invalid(where + ": not a JSON object");
    for (auto it = j.begin(); it != j.end(); ++it)
      if (it.key() != "timeline" && it.key() != "output" && it.key() != "outputs" &&
          it.key() != "index" && it.key() != "seed" && it.key() != "report")
        throw_invalid(where + ": unknown field \"" + it.key() +
                      "\" (timeline, output(s), index, seed, report)");
    Job job;
    if (!j.contains("timeline") || !j["timeline"].is_string())
      throw_invalid(where + ": field \"timeline\" (a path) is required");
    job.timeline = resolve(j["timeline"].get<std::string>());
    if (j.contains("output") == j.contains("outputs"))
      throw_invalid(where + ": give one of the fields \"output\" (a path) or \"outputs\" (paths)");
    if (j.contains("output")) {
      if (!j["output"].is_string()) throw_invalid(where + ": field \"output\" must be a path");
      job.outputs.push_back(resolve(j["output"].get<std::string>()));
    } else {
      if (!j["outputs"].is_array() || j["outputs"].empty())
        throw_invalid(where + ": field \"outputs\" must be a non-empty array of paths");
      for (const auto& x : j["outputs"]) {
        if (!x.is_string()) throw_invalid(where + ": field \"outputs\" must hold paths");
        job.outputs.push_back(resolve(x.get<std::string>()));
      }
    }
    if (j.contains("report")) {
      if (!j["report"].is_string()) throw_invalid(where + ": field \"report\" must be a path");
      job.report = resolve(j["report"].get<std::string>());
    }
    if (j.contains("index")) {
      if (!j["index"].is_number_integer() || j["index"].get<int64_t>() < 0)
        throw_invalid(where + ": field \"index\" must be an integer >= 0");
      job.index = j["index"].get<int>();
    }
    job.seed = base_seed + jobs.size();
    if (j.contains("seed")) {
      if (!j["seed"].is_number_unsigned())
        throw_invalid(where + ": field \"seed\" must be an integer >= 0");
      job.seed = j["seed"].get<uint64_t>();
    }
    std::vector<std::string> files = job.outputs;
    if (!job.report.empty()) files.push_back(job.report);
    for (const std::string& f : files) {
      const std::string key = std::filesystem::weakly_canonical(f).string();
      if (!seen.insert(key).second)
        throw_invalid(where + ": " + f + " is written by an earlier line too");
    }
    try {
      check_job_paths(job);
    } catch (const Error& e) {
      throw Error(e.code(), where + ": " + e.what());
    }
    jobs.push_back(std::move(job));
  }
  if (jobs.empty()) throw_invalid(path + ": no jobs (one JSON object per line)");
  return jobs;
}

// `generate --batch FILE`: every job is read and planned before the first is generated (a bad
// line stops the batch before any work); then the jobs run in order, or, with --distributed,
// each rank takes the next job from the group's counter until none is left.
int run_batch(const GenerateCliOptions& o) {
  if (!o.timeline.empty() || !o.outputs.empty() || !o.report.empty() || o.index >= 0)
    throw_invalid(
        "generate --batch: the timelines, outputs, --index and --report come from the "
        "batch file (give no TIMELINE, -o, --index or --report)");
  if (!o.edit.empty() || !o.regenerate.empty())
    throw_invalid("generate --batch: --edit and --regenerate take one timeline (not a batch)");
  const std::vector<Job> jobs = read_batch(o.batch, o.seed);
  const std::string model = o.files.model.empty() ? default_generator_model() : o.files.model;
  const GenerateOptions g = request_options(o);
  Engine engine = Engine::load(model, o.files.text_table);
  std::vector<Timeline> timelines;
  std::vector<Plan> plans;
  for (size_t k = 0; k < jobs.size(); ++k) {
    try {
      timelines.push_back(job_timeline(o, jobs[k]));
      plans.push_back(job_plan(engine, g, jobs[k], timelines.back()));
    } catch (const Error& e) {
      throw Error(e.code(), o.batch + " job " + std::to_string(k) + " (" + jobs[k].timeline +
                                "): " + e.what());
    }
  }
  const std::unique_ptr<dist::Group> group = app::connect_if_distributed(o.dist, "generate");
  std::unique_ptr<dist::SharedCounter> counter;
  if (group) counter = std::make_unique<dist::SharedCounter>(*group, "batch");
  const auto t0 = std::chrono::steady_clock::now();
  int mine = 0;
  for (int64_t next = 0;; ++next) {
    const int64_t k = counter ? counter->next() : next;
    if (k >= static_cast<int64_t>(jobs.size())) break;
    const Job& job = jobs[static_cast<size_t>(k)];
    std::printf("[%lld/%zu%s] %s (seed %llu)\n", static_cast<long long>(k + 1), jobs.size(),
                group ? (", " + group->where()).c_str() : "", job.timeline.c_str(),
                static_cast<unsigned long long>(job.seed));
    run_job(o, engine, model, g, job, timelines[static_cast<size_t>(k)],
            plans[static_cast<size_t>(k)], false);
    std::fflush(stdout);
    ++mine;
  }
  std::vector<double> done = {static_cast<double>(mine)};
  if (group) group->allreduce_sum(done, "waiting for the other ranks' jobs");
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!group || group->is_root())
    std::printf("batch: %d of %zu jobs done%s in %.1f s (%.2f jobs/s)\n", static_cast<int>(done[0]),
                jobs.size(),
                group ? (" by " + std::to_string(group->world()) + " ranks").c_str() : "", wall,
                done[0] / std::max(1e-9, wall));
  return app::kExitOk;
}

STMC_REGISTER_COMMAND(
    "generate", "Generate a motion from a timeline with a diffusion model", [](CLI::App* sub) {
      auto o = std::make_shared<GenerateCliOptions>();
      sub->add_option("timeline", o->timeline, "Timeline file (text or JSON format)");
      sub->add_option("-o,--output", o->outputs,
                      "Output file(s); format from the extension: .bvh .npz .json .glb");
      sub->add_option("--batch", o->batch,
                      "Many timelines with one model load: a JSON Lines file of {\"timeline\", "
                      "\"output\" or \"outputs\", \"seed\", \"index\", \"report\"} "
                      "(docs/distributed.md)")
          ->check(CLI::ExistingFile);
      app::add_distributed_options(sub, o->dist, "--batch: the jobs shared");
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
      return [o] {
        if (!o->batch.empty()) return run_batch(*o);
        if (o->dist.on) throw_invalid("generate --distributed shares the jobs of --batch FILE");
        return run_generate(*o);
      };
    });

}  // namespace

#endif  // STMC_WITH_TORCH
