// The libtorch sub-commands of `stmc eval`: train, retrieval, run (docs/results.md).
#ifdef STMC_WITH_TORCH
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli_distributed.h"
#include "cli_generation.h"
#include "command.h"
#include "engine/torch_runtime.h"
#include "eval/benchmark.h"
#include "eval_torch_commands.h"
#include "evaluator/benchmark_runner.h"
#include "evaluator/evaluator_retrieval.h"
#include "evaluator/evaluator_training.h"
#include "evaluator/prompt_scores.h"
#include "stmc/error.h"
#include "stmc/shipped_models.h"

namespace stmc::app {
namespace {

struct TrainArgs {
  evaluator::EvaluatorTrainOptions opt;
  int threads = 1;
  std::string benchmark;  // report retrieval on its atomic texts after training
};

struct RetrievalArgs {
  std::string data, evaluator, benchmark;
};

struct RunArgs {
  evaluator::BenchmarkRunOptions opt;
  std::string methods = "stmc,sinc,sinc-lerp,onetext,singletrack";
  std::string sampler;            // empty: the model's
  std::optional<int> switch_t;    // unset: the model's
  std::string context;            // empty: the model's
  std::optional<double> overlap;  // unset: the timeline's, else 0.5 s
  std::string skeleton;           // empty: fit
  std::string precision = "fp32";
  app::DistArgs dist;
};

void print_retrieval(const std::string& data, const std::string& evaluator_path,
                     const std::string& benchmark) {
  const evaluator::Evaluator ev = evaluator::Evaluator::load(evaluator_path);
  const eval::Benchmark b = eval::Benchmark::load(benchmark);
  const data::ClipIndex index = data::ClipIndex::load(data);
  const data::FeatureStore store = data::FeatureStore::load(data);
  data::check_clip_rows(index, store, data);
  const evaluator::RetrievalReport r = evaluator::evaluator_retrieval(ev, b, index, store);
  std::printf("evaluator %s on the test clips of %s:\n\n%s", evaluator_path.c_str(), b.name.c_str(),
              r.markdown().c_str());
}

int run_train(TrainArgs& a) {
  engine::configure_torch_threads(a.threads);
  a.opt.log = &std::cerr;
  if (!a.benchmark.empty()) eval::Benchmark::load(a.benchmark);  // validate before training
  const evaluator::EvaluatorTrainResult r = evaluator::train_evaluator({}, a.opt);
  std::printf("steps %lld  loss %.4f  %.0f s -> %s\n", static_cast<long long>(r.steps), r.loss,
              r.seconds, a.opt.out.c_str());
  if (!a.benchmark.empty()) print_retrieval(a.opt.data_dir, a.opt.out, a.benchmark);
  return kExitOk;
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string x;
  while (std::getline(ss, x, ','))
    if (!x.empty()) out.push_back(x);
  return out;
}

int run_run(RunArgs& a) {
  auto& o = a.opt;
  o.methods = split_list(a.methods);
  for (const auto& m : o.methods) parse_generation_mode(m);  // names checked before any work
  if (!a.sampler.empty()) o.sampler = parse_sampler_kind(a.sampler);
  o.switch_t = a.switch_t;
  if (!a.context.empty()) o.context = parse_crop_context(a.context);
  o.overlap_s = a.overlap;
  o.precision = parse_precision(a.precision);
  if (!a.skeleton.empty()) {
    o.cleanup_options.skeleton = parse_skeleton_source(a.skeleton);
    if (!o.cleanup) o.cleanup_options.feet = false;  // the skeleton alone, measured apart
    o.cleanup = true;
  }
  if (o.model.empty()) o.model = default_generator_model();
  if (o.evaluator.empty()) o.evaluator = evaluator::default_evaluator_model();
  if (o.out_dir.empty())
    o.out_dir = "eval_out/" + std::filesystem::path(o.benchmark).stem().string();
  engine::configure_torch_threads(o.threads);
  const std::unique_ptr<dist::Group> group = app::connect_if_distributed(a.dist, "eval run");
  o.group = group.get();
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  o.progress = [t0](int done, int total, const std::string& what) {
    const double el = std::chrono::duration<double>(Clock::now() - t0).count();
    const int width = 30;
    const int fill = total > 0 ? width * done / total : width;
    std::string bar(fill, '#');
    bar.resize(width, '.');
    std::string eta = "";
    if (done > 0 && done < total) {
      const int s = static_cast<int>(el / done * (total - done));
      eta = "  ETA " + std::to_string(s / 60) + "m" + std::to_string(s % 60) + "s";
    }
    std::fprintf(stderr, "\r[%s] %d/%d  %-24s%s   ", bar.c_str(), done, total, what.c_str(),
                 eta.c_str());
    if (done == total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  };
  const evaluator::BenchmarkRunResult r = evaluator::run_benchmark(o);
  if (group && !group->is_root()) {
    std::fprintf(stderr, "\neval run: %s done (rank 0 scores and writes the tables)\n",
                 group->where().c_str());
    return kExitOk;
  }
  const std::string stem = o.out_dir + "/" + evaluator::results_stem(o);
  std::printf("%s\nresults: %s.json, %s.md\n", r.markdown.c_str(), stem.c_str(), stem.c_str());
  return kExitOk;
}

}  // namespace

std::function<int()> add_torch_eval_commands(CLI::App* eval) {
  auto ta = std::make_shared<TrainArgs>();
  CLI::App* train = eval->add_subcommand("train", "Train the text-motion evaluator (InfoNCE)");
  train->add_option("--data", ta->opt.data_dir, "dataset folder written by `stmc data build`")
      ->required()
      ->check(CLI::ExistingDirectory);
  train->add_option("--out", ta->opt.out, "model file to write (replaced atomically)")->required();
  train->add_option("--minutes", ta->opt.minutes, "wall-time budget")->capture_default_str();
  train->add_option("--max-steps", ta->opt.max_steps, "stop after N steps (0: the budget)");
  train->add_option("--batch", ta->opt.batch, "clips per step")->capture_default_str();
  train->add_option("--lr", ta->opt.lr, "AdamW learning rate")->capture_default_str();
  train->add_option("--seed", ta->opt.seed, "seed")->capture_default_str();
  train
      ->add_option("--vocab-texts", ta->opt.vocab_texts,
                   "more texts whose words the model's vocabulary keeps (e.g. MTT texts.txt)")
      ->check(CLI::ExistingFile);
  train
      ->add_option("--benchmark", ta->benchmark,
                   "afterwards, report retrieval on this benchmark's test clips")
      ->check(CLI::ExistingFile);
  train->add_option("--threads", ta->threads, "libtorch threads")->capture_default_str();

  auto ra = std::make_shared<RetrievalArgs>();
  CLI::App* retr = eval->add_subcommand(
      "retrieval", "The evaluator's retrieval on a benchmark's ground-truth test clips");
  retr->add_option("--data", ra->data, "dataset folder")->required()->check(CLI::ExistingDirectory);
  retr->add_option("--benchmark", ra->benchmark, "benchmark manifest")
      ->required()
      ->check(CLI::ExistingFile);
  retr->add_option("--evaluator", ra->evaluator, "evaluator model (default: the shipped one)");

  struct CalibrateArgs {
    std::string data, evaluator, out;
  };
  auto ca = std::make_shared<CalibrateArgs>();
  CLI::App* cal = eval->add_subcommand(
      "calibrate",
      "The evaluator's scores of the dataset's test clips, for the prompt percentiles of "
      "generate's diagnostics (docs/cleanup.md)");
  cal->add_option("--data", ca->data, "dataset folder")->required()->check(CLI::ExistingDirectory);
  cal->add_option("--evaluator", ca->evaluator, "evaluator model (default: the shipped one)");
  cal->add_option("-o,--out", ca->out, "calibration file to write (.safetensors)")->required();

  auto rn = std::make_shared<RunArgs>();
  CLI::App* run = eval->add_subcommand(
      "run", "Generate a benchmark with each method and print the paper-style table");
  run->add_option("--benchmark", rn->opt.benchmark, "benchmark manifest (bench/mtt/*.json)")
      ->required()
      ->check(CLI::ExistingFile);
  run->add_option("--data", rn->opt.data_dir, "dataset folder of the ground-truth clips")
      ->required()
      ->check(CLI::ExistingDirectory);
  run->add_option("--methods", rn->methods, "comma-separated")->capture_default_str();
  run->add_option("--model", rn->opt.model, "generator model (default: the shipped one)");
  run->add_option("--evaluator", rn->opt.evaluator, "evaluator model (default: the shipped one)");
  run->add_option("--steps", rn->opt.steps, "sampler steps (DDIM; 0: the model's)");
  app::add_sampler_options(run, rn->sampler, rn->switch_t, rn->context);
  run->add_option("--overlap", rn->overlap, "transition overlap in seconds (default 0.5)");
  app::add_guidance_option(run, rn->opt.guidance);
  run->add_flag("--cleanup", rn->opt.cleanup,
                "Measure the motions after the clean-up that generate/serve/render apply "
                "(one skeleton + foot contacts; docs/cleanup.md); default: as decoded");
  run->add_option("--skeleton", rn->skeleton,
                  "With --cleanup: rotations (default) or fit; alone: only the one-skeleton "
                  "step, no foot clean-up")
      ->check(CLI::IsMember({"fit", "rotations"}));
  run->add_option("--limit", rn->opt.limit, "only the first N timelines (a quick look)");
  run->add_option("--out", rn->opt.out_dir,
                  "cache and results folder (default eval_out/<benchmark>); rerun to resume");
  run->add_option("--threads", rn->opt.threads, "libtorch threads")->capture_default_str();
  run->add_option("--batch", rn->opt.batch,
                  "timelines generated together in the same denoiser forwards (each with its "
                  "own seed: the same motions, more timelines per second)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app::add_distributed_options(run, rn->dist, "sharded generation");
  run->add_option("--precision", rn->precision,
                  "the denoiser's GEMMs: fp32 or bf16 (needs AVX512-BF16 or AMX; cached apart)")
      ->capture_default_str();

  return [ta, train, ra, retr, rn, run, ca, cal]() -> int {
    if (train->parsed()) return run_train(*ta);
    if (cal->parsed()) {
      const std::string ev =
          ca->evaluator.empty() ? evaluator::default_evaluator_model() : ca->evaluator;
      const int n = evaluator::write_calibration(ca->data, ev, ca->out);
      std::printf("calibrated %s on %d test captions -> %s\n", ev.c_str(), n, ca->out.c_str());
      return kExitOk;
    }
    if (retr->parsed()) {
      print_retrieval(ra->data,
                      ra->evaluator.empty() ? evaluator::default_evaluator_model() : ra->evaluator,
                      ra->benchmark);
      return kExitOk;
    }
    if (run->parsed()) return run_run(*rn);
    throw_internal("eval: no sub-command");
  };
}

}  // namespace stmc::app
#endif
