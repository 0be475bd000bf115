// AdamW and the EMA of the weights, written out (not torch::optim) so that their whole state is
// a list of tensors the checkpoint stores and restores exactly (docs/training.md).
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <vector>

namespace stmc::train {

struct AdamWOptions {
  double weight_decay = 0.01;
  double beta1 = 0.9, beta2 = 0.999, eps = 1e-8;
};

// torch.optim.AdamW (amsgrad off), single-tensor form, same operations in the same order:
//   p *= 1 − lr·wd;  m = β1·m + (1−β1)·g;  v = β2·v + (1−β2)·g²;
//   p −= lr/(1−β1^k) · m / (√v/√(1−β2^k) + eps).
// Weight decay applies to every parameter, as the reference's AdamW(model.parameters()).
class AdamW {
 public:
  AdamW(std::vector<torch::Tensor> params, AdamWOptions options);
  // One update from the parameters' .grad() (a parameter without a gradient is skipped).
  void step(double lr);
  int64_t steps() const { return steps_; }
  void set_steps(int64_t k) { steps_ = k; }
  std::vector<torch::Tensor>& exp_avg() { return m_; }
  std::vector<torch::Tensor>& exp_avg_sq() { return v_; }

 private:
  std::vector<torch::Tensor> params_, m_, v_;
  AdamWOptions opt_;
  int64_t steps_ = 0;
};

// The EMA decay used after `updates` updates: min(decay, (1 + k)/(10 + k)), so early weights
// are not dragged toward the random initialisation for thousands of steps.
double ema_decay_at(double decay, int64_t updates);
// ema = d·ema + (1 − d)·p for every pair (no gradient).
void ema_update(std::vector<torch::Tensor>& ema, const std::vector<torch::Tensor>& params,
                double d);

}  // namespace stmc::train
