// Batches and the loss of the trainer (spec §4), in libtorch.
//
// Loss: x0-prediction MSE on the valid frames, mean over the valid entries
//   sum(mask·(x̂0 − x0)²) / (n_valid_frames · 205).
// The reference's MSELoss(reduction="mean") on masked tensors divides by all B·L·205 entries,
// padding included, so its per-batch scale depends on how much padding the batch has; ours
// does not (docs/training.md). x_t = √ᾱ_t·x0 + √(1−ᾱ_t)·ε (q_sample, float32 coefficients as
// the reference's extract(...).to(tensor)), zero on padding.
#pragma once

#include <torch/torch.h>

#include <vector>

#include "model/mdm_denoiser.h"
#include "sampler/noise_schedule.h"
#include "train/crop_sampler.h"
#include "train/training_set.h"

namespace stmc::train {

struct TrainBatch {
  torch::Tensor x0;       // [B, L, 205] normalized features, zero on padding
  torch::Tensor mask;     // [B, L] bool
  torch::Tensor tx;       // [B, K, 100] normalized word vectors, zero on padded tokens
  torch::Tensor tx_mask;  // [B, K] bool; an empty text has no valid token (all masked)
};

// The text normalizer of word tokens: per-dimension mean and unbiased std over every token of
// every training caption (a dimension with std 0 gets 1). [dim] each.
struct TextStats {
  torch::Tensor mean, std;
};
TextStats text_stats(const TrainingSet& data);

// Gathers the crops' frames and caption tokens (an empty text for caption −1). The text is
// always padded to `n_tokens` (= model.n_text_tokens) tokens, so motion frame i sits at PE
// position 1 + n_tokens + R + i whatever the other captions of the batch: generation must pad
// the same way (docs/training.md).
TrainBatch make_batch(const TrainingSet& data, const std::vector<TrainClip>& clips,
                      const std::vector<CropSpec>& crops, const TextStats& text, int n_tokens);

// q_sample of x0 with `noise` at steps t ([B] int64), zero on padding.
torch::Tensor q_sample(const TrainBatch& b, const torch::Tensor& t, const torch::Tensor& noise,
                       const sampler::NoiseSchedule& schedule);

// Sum over valid entries of (pred − x0)² and the number of valid entries.
torch::Tensor masked_sq_error_sum(const torch::Tensor& pred, const TrainBatch& b);
int64_t valid_entries(const TrainBatch& b);

// Per-example loss weights for steps t ([B] int64): all 1 when min_snr_gamma is 0, else
// min(SNR_t, γ)/γ with SNR_t = ᾱ_t / (1 − ᾱ_t) (Min-SNR-γ for x0 prediction). [B] float32.
torch::Tensor loss_weights(const torch::Tensor& t, const sampler::NoiseSchedule& schedule,
                           double min_snr_gamma);

// The loss terms beyond the x0 MSE (TrainConfig "optim" fields of the same names). `mean`/`std`
// ([205] float32, the motion normalizer) are needed by the foot terms only.
struct LossOptions {
  double min_snr_gamma = 0;
  double root_weight = 1;
  double foot_velocity_weight = 0;
  double foot_contact_weight = 0;
  torch::Tensor mean, std;
  bool foot_terms() const { return foot_velocity_weight > 0 || foot_contact_weight > 0; }
};

// The frame-to-frame displacement of the ankles and feet (SMPL joints 7, 8, 10, 11) in the
// heading frame of the earlier frame, from unnormalized smplrifke features u [B, L, 205]:
// d_t.xy = Rz(ω_t)·p_{t+1}.xy − p_t.xy + v_t and d_t.z = (p_{t+1}.z + h_{t+1}) − (p_t.z + h_t),
// with p the pelvis-relative local joints, v the local pelvis velocity, ω the heading velocity
// and h the pelvis height (spec §6 decoding). Its norm is the world foot speed. [B, L−1, 4, 3].
torch::Tensor foot_displacement(const torch::Tensor& u);

// The foot term's sum over the valid frame pairs of b (both frames valid), per example [B]:
// Σ (foot_velocity_weight + foot_contact_weight·[|d_data| < 1 cm]) · ((d_pred − d_data)/1 cm)²
// over the 4 joints and 3 axes, d from foot_displacement of the unnormalized features.
torch::Tensor foot_loss_per_example(const torch::Tensor& pred, const TrainBatch& b,
                                    const LossOptions& o);

// The training loss before the division (differentiable): forward_train on q_sample(x0), each
// example's (root-weighted) squared error over its valid entries plus its foot term, times its
// loss_weights, summed. With the default options: the plain sum of squared errors.
torch::Tensor diffusion_loss_sum(model::MdmDenoiserImpl& net, const TrainBatch& b,
                                 const torch::Tensor& t, const torch::Tensor& noise,
                                 const sampler::NoiseSchedule& schedule, const LossOptions& o = {});
// diffusion_loss_sum divided by the number of valid entries (with the default options the plain
// mean over valid entries).
torch::Tensor diffusion_loss(model::MdmDenoiserImpl& net, const TrainBatch& b,
                             const torch::Tensor& t, const torch::Tensor& noise,
                             const sampler::NoiseSchedule& schedule, const LossOptions& o = {});

}  // namespace stmc::train
