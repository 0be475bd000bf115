// The `stmc train` loop over a Trainer: progress on a stream, validation, atomic checkpoints,
// model export, resume, and stopping at a step count or a wall-clock budget. Torch-free.
//
// Output folder: checkpoint.safetensors (the whole training state, replaced atomically),
// model.safetensors (the EMA weights as our model file), history.json (step, seconds, loss,
// val, val_ema per validation), config.json (the resolved config).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>

#include "train/train_config.h"
#include "train/trainer.h"
#include "train/training_set.h"

namespace stmc::dist {
class Group;
}

namespace stmc::train {

struct RunOptions {
  std::string out_dir;
  bool resume = false;          // continue from out_dir/checkpoint.safetensors (must exist)
  std::string init_from;        // fine-tune: start from another run's checkpoint (Trainer::
                                // load_checkpoint fine_tune); not with resume
  int64_t max_steps = -1;       // > 0 overrides config.max_steps (the total, not the increment)
  double max_minutes = 0;       // > 0: stop (and checkpoint) after this much wall time in this run
  std::ostream* log = nullptr;  // progress lines (nullptr: quiet)
  // Data-parallel (docs/distributed.md): this process is one rank of `group`. Rank 0 checks and
  // reads the out folder, sends its training state to the others, logs and writes every file;
  // the others only train. The time budget is rank 0's.
  dist::Group* group = nullptr;
};

struct RunResult {
  int64_t steps = 0;    // total steps done
  int64_t trained = 0;  // steps trained by this run (0: the target was reached before it)
  ValLoss val;          // after this run's last step (unset when it trained none)
  double seconds = 0;   // total training seconds
};

RunResult run_training(const TrainConfig& config, const TrainingSet& data, const RunOptions& opt);

std::string checkpoint_path(const std::string& out_dir);

}  // namespace stmc::train
