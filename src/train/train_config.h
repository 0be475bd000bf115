// The trainer's configuration (`stmc train --config FILE`, docs/training.md): model size,
// optimisation, EMA, crops and CFG dropout, and the sampling defaults the exported model
// carries. One JSON object with the sections below; a missing key keeps its default, an unknown
// key or a wrong value is rejected naming the file and field.
// Torch-free.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "model/mdm_config.h"

namespace stmc::train {

struct TrainConfig {
  // "model": the denoiser (spec §5). Our text tokens are GloVe words: tx_dim 100, one token per
  // word (n_text_tokens = the most words kept per caption, the rest is cut).
  model::MdmConfig model = default_model();

  // "optim": AdamW (spec §4: lr 1e-4, PyTorch's default weight decay 0.01, betas 0.9/0.999).
  double lr = 1e-4;
  double weight_decay = 0.01;
  double beta1 = 0.9, beta2 = 0.999, adam_eps = 1e-8;
  int warmup_steps = 0;  // linear lr warm-up from 0 (0 = none, as the reference)
  double grad_clip = 0;  // max global gradient norm (0 = none, as the reference)
  // Loss weighting over t: 0 = uniform x0 MSE (the reference); γ > 0 = Min-SNR-γ (Hang et al.
  // 2023) for x0 prediction, each example's MSE weighted by min(SNR_t, γ)/γ, so the low-noise
  // steps keep weight 1 and the steps with SNR below γ count less.
  double min_snr_gamma = 0;
  // Extra loss terms (docs/training.md "Extra loss terms"); the defaults give the reference's
  // plain MSE.
  // root_weight multiplies the squared error of the root features [0:4] (pelvis height, local
  // pelvis velocity, heading velocity): 4 of 205 numbers that carry the whole trajectory.
  double root_weight = 1;
  // Foot velocity: the frame-to-frame displacement of the ankles and feet decoded from the
  // predicted x0 (local joints + root velocity + heading velocity, heading-invariant) against the
  // data's, in units of 1 cm/frame; foot_contact_weight adds weight on the frames where the
  // data's foot moves under 1 cm/frame (in contact), so a sliding foot costs more.
  double foot_velocity_weight = 0;
  double foot_contact_weight = 0;
  // Cosine lr decay: from `lr` at step lr_decay_start down to lr_final at lr_decay_start +
  // lr_decay_steps, then held (0 steps = constant lr, as the reference). Steps are global, so a
  // resumed run can start its decay where the constant-lr run stopped.
  int64_t lr_decay_start = 0;
  int64_t lr_decay_steps = 0;
  double lr_final = 0;

  // "train"
  int batch_size = 64;
  // The batch's examples sorted by length and run as this many consecutive chunks with the
  // gradients accumulated: the same loss and gradient as one padded batch (padding affects
  // neither), less padding to compute. 1 = one padded batch.
  int micro_batches = 1;
  int64_t max_steps = 100000;
  uint64_t seed = 1234;
  double ema_decay = 0.999;  // the EMA weights are what gets exported
  int64_t val_every = 500;   // steps between validation losses (and checkpoints)
  int64_t checkpoint_every = 500;
  int log_every = 10;

  // "data": crops in seconds at fps (spec §4 CFG dropout / drop_trans; our crops replace the
  // reference's drop_motion_perc trimming).
  double fps = 20.0;
  double crop_min_s = 2.0, crop_max_s = 10.0;   // conditioned crops
  double trans_min_s = 0.5, trans_max_s = 3.0;  // unconditional "transition" crops
  double drop_cond = 0.10;                      // P(empty text)
  double drop_trans = 0.5;                      // P(transition crop | empty text)
  bool whole_multi_action = true;  // multi-action clips are taken whole (up to crop_max_s)
  // Body-part composition (SINC-style synthetic compositions, docs/training.md): with this
  // probability a conditioned example whose caption names only some body parts gets the other
  // parts' features from a random crop of another training clip, so the text is learnt to bind
  // its own parts whatever the rest of the body does (what STMC asks of a crop). 0 = off.
  double mix_parts = 0.0;
  // Where the donors come from (issue 18): with probability mix_donor_share the donor is drawn
  // among the clips whose action key has one of the actions in mix_donor_actions (the name
  // before any " (side)", e.g. "walk", "run", "stand"), else among all clips. Composition at
  // sampling time puts arm prompts over leg prompts, which the captured data never shows
  // together; uniform donors make such pairs a small share of the mixes. 0 / empty = off.
  std::vector<std::string> mix_donor_actions;
  double mix_donor_share = 0.0;
  // Rare-action balancing (0 = off: every clip once per epoch): the clips of an action (its
  // index.json action key) with n < balance_min_clips training clips are each visited
  // min(balance_max_repeat, ceil(balance_min_clips / n)) times per epoch (epoch_slots in
  // crop_sampler.h).
  int balance_min_clips = 0;
  int balance_max_repeat = 8;

  // "val": a fixed set, so the loss is comparable over time.
  int val_crops = 128;    // validation crops (fixed seed), each at every t of the grid
  int val_timesteps = 4;  // t grid: evenly spaced over 0..T-1
  int timesteps = 100;    // diffusion steps T (spec §4)

  // "sampling": not used by training; written into the exported model file's "sampling"
  // metadata (docs/model-format.md) as the CFG weight generation uses when none is given.
  // 0 = none (generation then uses the reference's 2.5).
  double sampling_guidance = 0;
  // The sampler and hybrid switch step generation uses when none is given ("" / 0: none, the
  // engine's defaults: ddpm, T / 2).
  std::string sampling_sampler;
  int sampling_switch_t = 0;
  std::string sampling_context;  // empty: none (generation uses shared)

  static model::MdmConfig default_model();
  void validate(const std::string& where) const;
  nlohmann::json to_json() const;
  static TrainConfig from_json(const nlohmann::json& j, const std::string& where);
  static TrainConfig load(const std::string& path);

  int frames(double seconds) const;  // round(seconds · fps)
  // The learning rate of optimisation step `step` (0-based): warm-up, then the cosine decay.
  double lr_at(int64_t step) const;
};

}  // namespace stmc::train
