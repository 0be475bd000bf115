// Classifier-free guidance over a batch of crops (spec §3 steps 2–3): x0 = u + w·(c − u) per
// crop, with the cond and uncond passes of all crops packed into few forwards (crop_grouping.h).
// The packing is fixed at construction, so each step only gathers x_t rows and runs forwards.
#pragma once

#include <torch/torch.h>

#include <vector>

#include "sampler/crop_grouping.h"
#include "sampler/denoiser.h"

namespace stmc::sampler {

// The text conditioning of the crop batch, in crop order (all timelines flattened).
struct CropTexts {
  torch::Tensor tx;              // [N, K, D] float32: normalized cond tokens, zero on padding
  torch::Tensor tx_mask;         // [N, K] bool
  torch::Tensor tx_uncond;       // [N, Ku, D] float32: normalized tokens of the empty text
  torch::Tensor tx_uncond_mask;  // [N, Ku] bool
  // Optional, [N] or empty: the crop's cond text is the empty text (transition crops), so its
  // two passes are the same forward and only one is run. Results are unchanged: u + w(c − c) = c.
  std::vector<bool> cond_is_uncond;
};

class GuidedDenoiser {
 public:
  // `lengths` [N]: valid frames per crop. guidance == 1 runs the cond pass only (the reference
  // skips CFG then). Validates the text tensors' shapes (Error kInvalidInput, naming them).
  GuidedDenoiser(Denoiser& denoiser, const CropTexts& texts, std::vector<int> lengths,
                 double guidance, const GroupingOptions& grouping);

  // crops [N, Lmax, F] float32 (values beyond each length are ignored), t in 0..T-1.
  // Returns the guided x0 [N, Lmax, F], zero beyond each crop's length.
  // `differentiable`: through Denoiser::forward_differentiable, so the result carries autograd
  // history back to `crops` (reconstruction guidance); otherwise under NoGradGuard.
  torch::Tensor operator()(const torch::Tensor& crops, int t, bool differentiable = false);

  const std::vector<ForwardGroup>& groups() const { return groups_; }
  GroupingStats stats() const { return grouping_stats(groups_); }
  int n_crops() const { return static_cast<int>(lengths_.size()); }

 private:
  struct Packed {
    torch::Tensor crop_ids;                  // [R] int64: crop of each row
    torch::Tensor mask;                      // [R, Lg] bool
    torch::Tensor tx;                        // [R, K, D]
    torch::Tensor tx_mask;                   // [R, K] bool
    torch::Tensor cond_pos, cond_crops;      // rows that are cond passes, and their crops
    torch::Tensor uncond_pos, uncond_crops;  // rows that are uncond passes, and their crops
    int length = 0;
  };

  Denoiser& denoiser_;
  std::vector<int> lengths_;
  double guidance_;
  std::vector<ForwardGroup> groups_;
  std::vector<Packed> packed_;
  std::vector<bool> cond_is_uncond_;
  torch::Tensor lengths_t_;  // [N] int64
};

}  // namespace stmc::sampler
