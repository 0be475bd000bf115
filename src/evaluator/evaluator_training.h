// `stmc eval train`: contrastive training of the evaluator on a `stmc data build` folder
// (docs/results.md, "The evaluator"). Per step: `batch` training clips (a shuffled order per
// epoch), a random 2–10 s window of each (multi-action clips whole, up to 10 s) and one of its
// captions; symmetric InfoNCE over the batch with temperature τ, where pairs of clips with the
// same action label (ClipIndex::action_key) or the same caption are not used as negatives (they
// are not wrong matches; TMR filters such negatives by text similarity). AdamW from src/train.
#pragma once

#include <cstdint>
#include <ostream>
#include <string>

#include "evaluator/evaluator_net.h"

namespace stmc::evaluator {

struct EvaluatorTrainOptions {
  std::string data_dir;
  std::string out;          // the model file, replaced atomically at every checkpoint
  std::string vocab_texts;  // optional: more texts whose words the shipped vocabulary keeps
  double minutes = 25;      // wall-time budget
  int64_t max_steps = 0;    // 0: until the budget
  int batch = 64;
  double lr = 3e-4;
  int warmup = 200;
  double checkpoint_s = 120;  // write the model file this often
  uint64_t seed = 1;
  std::ostream* log = nullptr;
};

struct EvaluatorTrainResult {
  int64_t steps = 0;
  double seconds = 0;
  double loss = 0;  // mean over the last 100 steps
};

EvaluatorTrainResult train_evaluator(const EvaluatorConfig& config,
                                     const EvaluatorTrainOptions& options);

}  // namespace stmc::evaluator
