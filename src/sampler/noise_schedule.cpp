#include "sampler/noise_schedule.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "stmc/error.h"

namespace stmc::sampler {

NoiseSchedule NoiseSchedule::cosine(int timesteps, double s) {
  if (timesteps < 1) {
    throw_invalid("diffusion steps must be >= 1 (got " + std::to_string(timesteps) + ")");
  }
  if (!(s > 0.0) || !std::isfinite(s)) throw_invalid("cosine schedule offset s must be > 0");
  const double kPi = 3.14159265358979323846;
  const int n = timesteps;
  // x = linspace(0, T, T+1), as the reference; ᾱ(x) / ᾱ(0).
  std::vector<double> ac(n + 1);
  for (int i = 0; i <= n; ++i) {
    const double x = static_cast<double>(i);
    const double c = std::cos(((x / n) + s) / (1.0 + s) * kPi * 0.5);
    ac[i] = c * c;
  }
  const double ac0 = ac[0];
  for (double& v : ac) v /= ac0;
  std::vector<double> betas(n);
  for (int t = 0; t < n; ++t) betas[t] = std::clamp(1.0 - ac[t + 1] / ac[t], 0.0, 0.999);
  return NoiseSchedule(std::move(betas));
}

NoiseSchedule::NoiseSchedule(std::vector<double> betas) : betas_(std::move(betas)) {
  const size_t n = betas_.size();
  alphas_.resize(n);
  alphas_cumprod_.resize(n);
  alphas_cumprod_prev_.resize(n);
  sqrt_alphas_cumprod_.resize(n);
  sqrt_one_minus_alphas_cumprod_.resize(n);
  posterior_variance_.resize(n);
  posterior_mean_coef1_.resize(n);
  posterior_mean_coef2_.resize(n);
  double prod = 1.0;
  for (size_t t = 0; t < n; ++t) {
    alphas_[t] = 1.0 - betas_[t];
    alphas_cumprod_prev_[t] = prod;
    prod *= alphas_[t];
    alphas_cumprod_[t] = prod;
  }
  for (size_t t = 0; t < n; ++t) {
    const double ac = alphas_cumprod_[t];
    const double ac_prev = alphas_cumprod_prev_[t];
    sqrt_alphas_cumprod_[t] = std::sqrt(ac);
    sqrt_one_minus_alphas_cumprod_[t] = std::sqrt(1.0 - ac);
    posterior_variance_[t] = betas_[t] * (1.0 - ac_prev) / (1.0 - ac);
    posterior_mean_coef1_[t] = betas_[t] * std::sqrt(ac_prev) / (1.0 - ac);
    posterior_mean_coef2_[t] = (1.0 - ac_prev) * std::sqrt(alphas_[t]) / (1.0 - ac);
  }
}

}  // namespace stmc::sampler
