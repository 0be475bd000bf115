// `stmc train --data DIR --config FILE --out DIR [--resume] [--init-from CKPT] [--stats FILE]
// [--threads N] [--max-steps N] [--max-minutes M] [--distributed]`: trains the MDM-SMPL denoiser on
// a `stmc data build` folder (docs/training.md). Progress goes to stderr; the output folder holds
// the checkpoint (replaced atomically), the exported EMA model file and the loss history.
#ifdef STMC_WITH_TORCH
#include <iostream>
#include <memory>

#include "cli_distributed.h"
#include "command.h"
#include "engine/torch_runtime.h"
#include "stmc/error.h"
#include "train/train_loop.h"

namespace {

struct TrainArgs {
  std::string data, config, out, init_from, stats;
  bool resume = false;
  // 1 measured 2.7x faster than 2 on the shared 2-core VM (docs/training.md, "Threads").
  int threads = 1;
  int64_t max_steps = -1;
  double max_minutes = 0;
  stmc::app::DistArgs dist;
};

STMC_REGISTER_COMMAND(
    "train", "Train a text-to-motion denoiser on a dataset folder", [](CLI::App* sub) {
      auto a = std::make_shared<TrainArgs>();
      sub->add_option("--data", a->data, "dataset folder written by `stmc data build`")->required();
      sub->add_option("--config", a->config,
                      "training config (JSON, see configs/); with --resume defaults to the "
                      "checkpoint's");
      sub->add_option("--out", a->out, "output folder (checkpoint, model, history)")->required();
      sub->add_flag("--resume", a->resume, "continue from OUT/checkpoint.safetensors");
      sub->add_option("--init-from", a->init_from,
                      "fine-tune: start from another run's checkpoint.safetensors (weights, EMA, "
                      "optimizer, step) on this --data")
          ->check(CLI::ExistingFile);
      sub->add_option("--stats", a->stats,
                      "normalize with this stats.safetensors (the base run's dataset) instead of "
                      "the --data folder's; give it again on --resume")
          ->check(CLI::ExistingFile);
      sub->add_option("--threads", a->threads, "libtorch intra-op threads (default 1)")
          ->check(CLI::Range(1, 256));
      sub->add_option("--max-steps", a->max_steps, "total steps (overrides train.max_steps)")
          ->check(CLI::PositiveNumber);
      sub->add_option("--max-minutes", a->max_minutes,
                      "stop and checkpoint after this much wall time")
          ->check(CLI::NonNegativeNumber);
      stmc::app::add_distributed_options(sub, a->dist, "data-parallel training");
      return [a] {
        using namespace stmc;
        if (a->config.empty() && !a->resume)
          throw_invalid("train: --config FILE is required (see configs/)");
        const train::TrainConfig cfg =
            a->config.empty() ? train::checkpoint_config(train::checkpoint_path(a->out))
                              : train::TrainConfig::load(a->config);
        engine::configure_torch_threads(a->threads);
        const std::unique_ptr<dist::Group> group = app::connect_if_distributed(a->dist, "train");
        const bool root = !group || group->is_root();
        if (root) std::cerr << "train: loading " << a->data << " ..." << std::endl;
        const train::TrainingSet data =
            train::TrainingSet::load_dir(a->data, cfg.model.n_text_tokens, 1, a->stats);
        if (root)
          std::cerr << "train: " << data.fingerprint() << ", " << a->threads << " threads"
                    << std::endl;
        train::RunOptions opt;
        opt.out_dir = a->out;
        opt.resume = a->resume;
        opt.init_from = a->init_from;
        opt.max_steps = a->max_steps;
        opt.max_minutes = a->max_minutes;
        opt.log = root ? &std::cerr : nullptr;
        opt.group = group.get();
        const train::RunResult r = train::run_training(cfg, data, opt);
        if (!root) return app::kExitOk;
        if (r.trained == 0) {
          std::printf(
              "steps %lld  (already reached: no step trained, files written again)  "
              "train time %.0f s\n",
              static_cast<long long>(r.steps), r.seconds);
        } else {
          std::printf("steps %lld  val %.4f  val(ema) %.4f  train time %.0f s\n",
                      static_cast<long long>(r.steps), r.val.model, r.val.ema, r.seconds);
        }
        return app::kExitOk;
      };
    });

}  // namespace
#endif
