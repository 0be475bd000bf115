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

// The training loss (differentiable): forward_train on q_sample(x0), the squared error of each
// valid entry weighted by its example's loss_weights, summed and divided by the number of
// valid entries (with γ = 0 the plain mean over valid entries).
torch::Tensor diffusion_loss(model::MdmDenoiserImpl& net, const TrainBatch& b,
                             const torch::Tensor& t, const torch::Tensor& noise,
                             const sampler::NoiseSchedule& schedule, double min_snr_gamma = 0);
// The same loss before the division: the (weighted) sum of squared errors over valid entries.
torch::Tensor diffusion_loss_sum(model::MdmDenoiserImpl& net, const TrainBatch& b,
                                 const torch::Tensor& t, const torch::Tensor& noise,
                                 const sampler::NoiseSchedule& schedule, double min_snr_gamma = 0);

}  // namespace stmc::train
