// Sampling one or more timelines with STMC or the SINC baselines (spec §3, reference
// GaussianDiffusion.stmc_forward / sinc_baseline). `onetext` and `singletrack` are plain STMC on
// timelines derived by the timeline module, so the sampler only knows these three modes.
#pragma once

#include <torch/torch.h>

#include <functional>
#include <string>
#include <vector>

#include "sampler/crop_grouping.h"
#include "sampler/crop_layout.h"
#include "sampler/denoiser.h"
#include "sampler/diffusion_loop.h"
#include "sampler/guided_denoiser.h"
#include "sampler/noise_schedule.h"
#include "sampler/noise_source.h"
#include "stmc/plan.h"

namespace stmc::sampler {

enum class SamplingMode {
  kStmc,      // x_t on the full timeline, per-step combine with the transitions subtracted
  kSinc,      // independent crops with their own x_t, hard combine at the end
  kSincLerp,  // kSinc + the linear ramp over the bp_trans_info_lerp windows
};
enum class Solver { kDdpm, kDdim };

// What a crop sees of the body parts it does not drive (STMC mode; docs/composition.md).
enum class CropContext {
  kShared,  // the timeline's x_t, as the reference: every crop sees the whole composed body
  kOwn,     // a state of its own, denoised with the crop's own predictions as in SINC; the
            // places it drives (CropLayout::driven) stay the timeline's, stitched as usual
};

// "stmc", "sinc", "sinc-lerp" (also "sinc_lerp"); throws Error(kInvalidInput) otherwise.
SamplingMode parse_sampling_mode(const std::string& name);
const char* sampling_mode_name(SamplingMode mode);

// Inpainting (docs/editing.md): known values in the normalized feature space of the timelines
// [S, T, F] and how strongly each (frame, feature) is held to them, in [0, 1]. At every step
// x_t <- x_t + w·(q(x_t | known) − x_t), q drawn from `noise` (its own stream, so the sampler's
// draws are those of a run without imputation), and the result x0 <- lerp(x0, known, w).
struct Imputation {
  torch::Tensor known;   // [S, T, F] float32, normalized
  torch::Tensor weight;  // [S, T, F] float32 in [0, 1]; 0 = free
  NoiseSource* noise = nullptr;
  bool defined() const { return known.defined(); }
};

// Reconstruction guidance (docs/editing.md), STMC mode only. At every step, before the
// denoiser's pass, the state moves against the gradient of `loss` (the combined x0
// [S, T, F], normalized, as the model predicts it from the state: differentiable, through
// Denoiser::forward_differentiable) by the step that would remove `strength` of the loss to
// first order: x_t <- x_t − strength·L/|∇L|²·∇L. The model then reads the changed state, so
// what it derives from other features (the root from the legs) follows. guide_x0 is not in
// the loss.
struct StateGuidance {
  std::function<torch::Tensor(const torch::Tensor& x0)> loss;
  double strength = 1.0;
};

struct SamplerOptions {
  SamplingMode mode = SamplingMode::kStmc;
  Solver solver = Solver::kDdpm;
  NoiseScale noise_scale = NoiseScale::kReference;  // DDPM only
  int deterministic_from = 1 << 30;                 // DDPM only: DDIM (η = 0) steps for t >= this
  int ddim_steps = 0;                               // 0: all T steps
  double ddim_eta = 0.0;
  double guidance = 2.5;  // w in u + w(c − u); 1 disables the uncond pass
  GroupingOptions grouping;
  LoopHooks hooks;
  CropContext context = CropContext::kShared;
  // Diagnostics: at every step t, the CFG x0 prediction of every crop [N, Lmax, F] and, in STMC
  // mode, their combine [S, T, F] (undefined in the SINC modes), both normalized.
  std::function<void(int t, const torch::Tensor& crops_x0, const torch::Tensor& combined_x0)> on_x0;
  Imputation imputation;
  // STMC mode only: at every step t, the combined x0 [S, T, F] (normalized) -> a guided x0 of the
  // same shape (root waypoints; docs/editing.md). Called before the step's update.
  std::function<torch::Tensor(int t, const torch::Tensor& x0)> guide_x0;
  StateGuidance state_guidance;  // STMC mode only: reconstruction guidance
  // STMC mode only, per timeline (empty: none): the end joins the start. A wrap crop over the
  // last and the first `loop_frames` frames (fewer for short timelines) is denoised with the
  // empty text, as a transition, and blended into the combine with a weight that peaks at the
  // seam.
  std::vector<bool> loop;
  int loop_frames = 20;
};

struct SampleResult {
  torch::Tensor x0;        // [n_seq, n_frames, F] float32, normalized; frames >= max_t[i] are 0
  std::vector<int> max_t;  // per timeline
  GroupingStats batching;  // per denoising step
};

// Runs the sampler over `plans` (one per timeline, padded to the longest). `texts` has one row
// per crop in plan order (plan 0's all_intervals, then plan 1's, ...). SINC modes need plans made
// with uncond = false. Everything is validated before the first forward.
SampleResult sample_timelines(Denoiser& denoiser, const NoiseSchedule& schedule,
                              const std::vector<Plan>& plans, const CropTexts& texts,
                              const BodyPartFeatures& features, NoiseSource& noise,
                              const SamplerOptions& options);

}  // namespace stmc::sampler
