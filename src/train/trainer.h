// The MDM-SMPL trainer (docs/training.md): one optimisation step at a time, validation on a
// fixed set, EMA weights, exact checkpoints and the model-file export. Torch-free interface
// (the state lives behind a pointer) so the CLI and the loop need no torch headers.
//
// Randomness: crops and CFG dropout come from an mt19937_64, t, noise and dropout masks from
// libtorch's default CPU generator (seeded from config.seed); both states, the data-loader
// position (epoch, position), the AdamW moments and the EMA are in the checkpoint, so training
// N steps straight or N/2 + save + load + N/2 gives the same weights bit for bit (same thread
// count and build).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "io/safetensors.h"
#include "model/model_file.h"
#include "train/train_config.h"
#include "train/training_set.h"

namespace stmc::dist {
class Group;
}

namespace stmc::train {

struct ValLoss {
  double model = 0;  // the trained weights
  double ema = 0;    // the EMA weights (what gets exported)
  // The EMA loss at each t of the validation grid (config.val_timesteps values, ascending):
  // the low-t entries say how well the model reconstructs nearly clean motion, which is what
  // the last sampling steps rely on.
  std::vector<double> ema_by_t;
  std::vector<int64_t> t;
};

struct HistoryEntry {
  int64_t step = 0;
  double seconds = 0;  // training wall time so far (all runs of this out dir)
  double loss = 0;     // mean training loss since the previous entry
  double val = 0, val_ema = 0;
  std::vector<double> val_ema_by_t;  // per t of the grid (empty in older checkpoints)
};

class Trainer {
 public:
  // A fresh model from config.seed. `data` must outlive the trainer.
  Trainer(const TrainConfig& config, const TrainingSet& data);
  ~Trainer();
  Trainer(const Trainer&) = delete;
  Trainer& operator=(const Trainer&) = delete;

  double step();  // one optimisation step; returns the batch loss
  ValLoss validate();

  // Data-parallel training (docs/distributed.md): this trainer becomes one rank of `group`
  // (which must outlive it). Every rank draws the whole global batch's crops, t and noise from
  // the same streams (integers and one randn: cheap) and computes only its share of the rows
  // (sorted by length and dealt round robin, then cut into micro_batches); the gradients are
  // summed over the ranks by dist::GradientReducer, so each rank's AdamW and EMA make the same
  // update, that of one process with the whole batch up to float summation order. Dropout masks
  // come from a stream per rank and step, which leaves the shared stream alone; the checkpoint
  // therefore does not depend on the world size, and a run resumes with any. validate() splits
  // its batches over the ranks and sums. Throws when the ranks' configs or data differ.
  void set_distributed(dist::Group* group);
  int64_t bytes_all_reduced_per_step() const;  // 0 unless distributed
  int64_t steps_done() const;
  const TrainConfig& config() const;
  int64_t n_parameters() const;

  // Training seconds and history, kept in the checkpoint (the loop fills them).
  double& seconds();
  std::vector<HistoryEntry>& history();

  // One safetensors file, written atomically (temp + rename): weights, EMA, AdamW moments,
  // RNG states, loader position, step, config, history.
  void save_checkpoint(const std::string& path) const;
  // Restores everything save_checkpoint wrote. The checkpoint's model architecture and data
  // fingerprint must equal this trainer's, and so must its motion normalizer where it has one
  // (errors name the field).
  // fine_tune: start from another run's checkpoint on this trainer's data (which may differ):
  // weights, EMA, AdamW moments, step, seconds, history and the text normalizer are taken; the
  // data fingerprint is not checked, and the loader order and random streams stay this
  // trainer's own (from its config seed). The motion normalizer is the data's: pass the base
  // run's stats (TrainingSet::load_dir stats_path) to keep the one the weights were trained with.
  void load_checkpoint(const std::string& path, bool fine_tune = false);
  // The same as bytes (what a distributed run sends from rank 0 to the others).
  std::string checkpoint_bytes() const;
  void load_checkpoint_bytes(const std::string& bytes, const std::string& label,
                             bool fine_tune = false);

  // The EMA weights as our model file, with the motion/text normalizers and the vocabulary.
  model::ModelFile export_model(bool ema = true) const;
  // Weights by reference name ("denoiser.*"), for tests.
  io::SafeTensors weights(bool ema) const;
  // The gradients of the last step (before the optimizer used them), by the same names.
  io::SafeTensors gradients() const;

 private:
  io::SafeTensors checkpoint_tensors() const;
  void load_checkpoint_tensors(const io::SafeTensors& st, const std::string& label, bool fine_tune);
  struct State;
  std::unique_ptr<State> s_;
};

// The config stored in a checkpoint (to resume with it).
TrainConfig checkpoint_config(const std::string& path);

}  // namespace stmc::train
