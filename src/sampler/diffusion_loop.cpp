#include "sampler/diffusion_loop.h"

#include <cmath>
#include <string>

#include "stmc/error.h"

namespace stmc::sampler {
namespace {

void check_cancel(const LoopHooks& hooks, int step, int total) {
  if (hooks.cancel != nullptr && hooks.cancel->load(std::memory_order_relaxed)) {
    throw Error(ErrorCode::kCancelled, "sampling cancelled at step " + std::to_string(step) +
                                           " of " + std::to_string(total));
  }
}

}  // namespace

torch::Tensor draw_noise(NoiseSource& noise, const std::vector<int64_t>& shape) {
  torch::Tensor z = torch::empty(shape, torch::kFloat32);
  noise.next(shape, z.data_ptr<float>());
  return z;
}

torch::Tensor ddpm_sample(const NoiseSchedule& schedule, const std::vector<int64_t>& shape,
                          const X0Fn& x0_fn, NoiseSource& noise, NoiseScale scale,
                          const LoopHooks& hooks, int deterministic_from) {
  torch::NoGradGuard no_grad;
  const int n_steps = schedule.timesteps();
  const std::vector<double>& ac = schedule.alphas_cumprod();
  torch::Tensor x = draw_noise(noise, shape);  // x_T
  torch::Tensor x0;
  for (int t = n_steps - 1, step = 0; t >= 0; --t, ++step) {
    check_cancel(hooks, step, n_steps);
    if (hooks.impute) x = hooks.impute(t, x);
    x0 = x0_fn(x, t);
    if (t >= deterministic_from && t > 0) {
      // DDIM (η = 0) from t to t−1: x_{t−1} = √ᾱ_{t−1}·x0 + √(1−ᾱ_{t−1})·ε̂, no draw.
      const double b = std::sqrt(1.0 - ac[t - 1]) / std::sqrt(1.0 - ac[t]);
      const double a = std::sqrt(ac[t - 1]) - b * std::sqrt(ac[t]);
      x = static_cast<float>(a) * x0 + static_cast<float>(b) * x;
      if (hooks.on_step) hooks.on_step(t, x);
      if (hooks.progress) hooks.progress(step + 1, n_steps);
      continue;
    }
    // Constants are float64; cast to the state's dtype on use, as the reference's extract().
    const float c1 = static_cast<float>(schedule.posterior_mean_coef1()[t]);
    const float c2 = static_cast<float>(schedule.posterior_mean_coef2()[t]);
    const double var = schedule.posterior_variance()[t];
    const float sigma = static_cast<float>(scale == NoiseScale::kReference ? var : std::sqrt(var));
    torch::Tensor mean = c1 * x0 + c2 * x;        // [shape]
    x = mean + sigma * draw_noise(noise, shape);  // x_{t-1}
    if (hooks.on_step) hooks.on_step(t, x);
    if (hooks.progress) hooks.progress(step + 1, n_steps);
  }
  return x0;
}

std::vector<int> ddim_timesteps(int timesteps, int steps) {
  if (steps < 1 || steps > timesteps) {
    throw_invalid("DDIM steps must be in 1.." + std::to_string(timesteps) + " (got " +
                  std::to_string(steps) + ")");
  }
  std::vector<int> tau(steps);
  for (int j = 0; j < steps; ++j) {
    // round((j+1)·T/steps) with halves up, in integers.
    const long long num = 2LL * (j + 1) * timesteps + steps;
    tau[j] = static_cast<int>(num / (2LL * steps)) - 1;
  }
  return tau;
}

torch::Tensor ddim_sample(const NoiseSchedule& schedule, const std::vector<int64_t>& shape,
                          const X0Fn& x0_fn, NoiseSource& noise, int steps, double eta,
                          const LoopHooks& hooks) {
  if (!(eta >= 0.0) || !std::isfinite(eta)) throw_invalid("DDIM eta must be >= 0");
  torch::NoGradGuard no_grad;
  const std::vector<int> tau = ddim_timesteps(schedule.timesteps(), steps);
  const std::vector<double>& ac = schedule.alphas_cumprod();
  torch::Tensor x = draw_noise(noise, shape);  // x_T
  torch::Tensor x0;
  for (int j = steps - 1, step = 0; j >= 0; --j, ++step) {
    check_cancel(hooks, step, steps);
    const int t = tau[j];
    const double a_t = ac[t];
    const double a_prev = j > 0 ? ac[tau[j - 1]] : 1.0;
    const double sigma = eta * std::sqrt((1.0 - a_prev) / (1.0 - a_t)) *
                         std::sqrt(std::max(0.0, 1.0 - a_t / a_prev));
    // x_prev = a·x0 + b·x_t + σ·z with the ε terms folded into double coefficients:
    // b = √(1−ᾱ_prev−σ²)/√(1−ᾱ_t), a = √ᾱ_prev − b·√ᾱ_t.
    const double b = std::sqrt(std::max(0.0, 1.0 - a_prev - sigma * sigma)) / std::sqrt(1.0 - a_t);
    const double a = std::sqrt(a_prev) - b * std::sqrt(a_t);
    if (hooks.impute) x = hooks.impute(t, x);
    x0 = x0_fn(x, t);
    x = static_cast<float>(a) * x0 + static_cast<float>(b) * x;  // [shape]
    if (sigma > 0.0) x = x + static_cast<float>(sigma) * draw_noise(noise, shape);
    if (hooks.on_step) hooks.on_step(t, x);
    if (hooks.progress) hooks.progress(step + 1, steps);
  }
  return x0;
}

}  // namespace stmc::sampler
