// The seam between samplers and models: a sampler only sees this interface (architecture note),
// so it can be tested with fake denoisers and run with any model family.
#pragma once

#include <torch/torch.h>

namespace stmc::sampler {

struct DenoiserInput {
  torch::Tensor x;        // [B, L, F] float32: x_t in normalized feature space, zero on padding
  torch::Tensor mask;     // [B, L] bool: frame validity (true = real frame)
  torch::Tensor t;        // [B] int64: diffusion step per element (0..T-1)
  torch::Tensor tx;       // [B, K, D] float32: normalized text tokens, zero on padded tokens
  torch::Tensor tx_mask;  // [B, K] bool: text token validity
};

class Denoiser {
 public:
  virtual ~Denoiser() = default;
  // The x0 prediction in normalized feature space, [B, L, F] float32. Values at padded frames
  // are unspecified. Must not keep references to the inputs.
  virtual torch::Tensor forward(const DenoiserInput& in) = 0;
  // The same prediction, differentiable in in.x (libtorch autograd; the weights stay frozen),
  // for reconstruction guidance (docs/editing.md). Error(kUnsupported) where a denoiser has
  // none.
  virtual torch::Tensor forward_differentiable(const DenoiserInput& in);
  virtual int n_features() const = 0;
};

}  // namespace stmc::sampler
