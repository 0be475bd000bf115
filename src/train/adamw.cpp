#include "train/adamw.h"

#include <algorithm>
#include <cmath>

namespace stmc::train {

AdamW::AdamW(std::vector<torch::Tensor> params, AdamWOptions options)
    : params_(std::move(params)), opt_(options) {
  for (const auto& p : params_) {
    m_.push_back(torch::zeros_like(p));
    v_.push_back(torch::zeros_like(p));
  }
}

void AdamW::step(double lr) {
  torch::NoGradGuard no_grad;
  ++steps_;
  const double bc1 = 1.0 - std::pow(opt_.beta1, static_cast<double>(steps_));
  const double bc2_sqrt = std::sqrt(1.0 - std::pow(opt_.beta2, static_cast<double>(steps_)));
  for (size_t i = 0; i < params_.size(); ++i) {
    torch::Tensor& p = params_[i];
    const torch::Tensor& g = p.grad();
    if (!g.defined()) continue;
    p.mul_(1.0 - lr * opt_.weight_decay);
    m_[i].lerp_(g, 1.0 - opt_.beta1);
    v_[i].mul_(opt_.beta2).addcmul_(g, g, 1.0 - opt_.beta2);
    const torch::Tensor denom = (v_[i].sqrt() / bc2_sqrt).add_(opt_.eps);
    p.addcdiv_(m_[i], denom, -lr / bc1);
  }
}

double ema_decay_at(double decay, int64_t updates) {
  const double k = static_cast<double>(updates);
  return std::min(decay, (1.0 + k) / (10.0 + k));
}

void ema_update(std::vector<torch::Tensor>& ema, const std::vector<torch::Tensor>& params,
                double d) {
  torch::NoGradGuard no_grad;
  for (size_t i = 0; i < ema.size(); ++i) ema[i].mul_(d).add_(params[i], 1.0 - d);
}

}  // namespace stmc::train
