// The reverse-diffusion loops as free functions over an x0-prediction callback (the model
// predicts x0: spec §4 `prediction: x`). The callback owns everything mode-specific (cropping,
// CFG, stitching); the loops own the schedule, the noise draws and their order, progress and
// cancellation.
#pragma once

#include <torch/torch.h>

#include <atomic>
#include <functional>
#include <vector>

#include "sampler/noise_schedule.h"
#include "sampler/noise_source.h"

namespace stmc::sampler {

// x_t [same shape as the state], t in 0..T-1 -> the x0 estimate, same shape.
using X0Fn = std::function<torch::Tensor(const torch::Tensor& x_t, int t)>;

struct LoopHooks {
  // After each step: (steps done, total steps). Called on the sampling thread.
  std::function<void(int step, int total)> progress;
  // Checked before every step; when set, the loop throws Error(kCancelled).
  const std::atomic<bool>* cancel = nullptr;
  // After each step at diffusion step t, with the new state x_{t-1} (golden `xt_after_tS`).
  std::function<void(int t, const torch::Tensor& x)> on_step;
  // Before each step at diffusion step t: the state to denoise instead of x_t (inpainting puts
  // the known frames, noised to t, in place; docs/editing.md). Unset: x_t as it is.
  std::function<torch::Tensor(int t, const torch::Tensor& x)> impute;
};

enum class NoiseScale {
  kReference,  // σ_t = posterior variance β̃_t, as the reference (spec §3 step 5, §12)
  kTextbook,   // σ_t = sqrt(β̃_t) (Ho et al. 2020)
};

// Ancestral DDPM over all T steps (reference p_sample loop): x_T = draw 0; for t = T−1..0:
// x0 = fn(x_t, t); x_{t−1} = coef1[t]·x0 + coef2[t]·x_t + σ_t·draw; draws 1..T, the last one
// multiplied by σ_0 = 0 (still drawn, to keep the reference's order). Returns the x0 of the last
// step (the reference returns xstart, not x_{−1}).
torch::Tensor ddpm_sample(const NoiseSchedule& schedule, const std::vector<int64_t>& shape,
                          const X0Fn& x0_fn, NoiseSource& noise, NoiseScale scale,
                          const LoopHooks& hooks = {}, int deterministic_from = 1 << 30);

// DDIM timesteps for `steps` of T (1 <= steps <= T), ascending: "trailing" spacing
// τ_j = round((j+1)·T/steps) − 1, j = 0..steps−1 (Lin et al. 2024, "Common diffusion noise
// schedules and sample steps are flawed", Table 2). It always contains T−1, so sampling starts
// from the pure-noise level the model was trained on; steps = T gives every step.
std::vector<int> ddim_timesteps(int timesteps, int steps);

// DDIM (Song et al. 2021) on the same x0 model: from τ_j to τ_{j−1} (ᾱ = 1 past the last),
// ε = (x_t − √ᾱ_t·x0)/√(1−ᾱ_t), σ = η·√((1−ᾱ_prev)/(1−ᾱ_t))·√(1−ᾱ_t/ᾱ_prev),
// x_prev = √ᾱ_prev·x0 + √(1−ᾱ_prev−σ²)·ε + σ·z. η = 0 is deterministic after draw 0 (no more
// draws); η = 1 with steps = T is ancestral DDPM with the textbook σ. Returns the last x0.
torch::Tensor ddim_sample(const NoiseSchedule& schedule, const std::vector<int64_t>& shape,
                          const X0Fn& x0_fn, NoiseSource& noise, int steps, double eta,
                          const LoopHooks& hooks = {});

// The next draw of `noise` as a float32 tensor of `shape`.
torch::Tensor draw_noise(NoiseSource& noise, const std::vector<int64_t>& shape);

}  // namespace stmc::sampler
