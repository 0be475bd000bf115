#include "sampler/timeline_sampler.h"

#include <cmath>

#include "stmc/error.h"

namespace stmc::sampler {

SamplingMode parse_sampling_mode(const std::string& name) {
  if (name == "stmc") return SamplingMode::kStmc;
  if (name == "sinc") return SamplingMode::kSinc;
  if (name == "sinc-lerp" || name == "sinc_lerp") return SamplingMode::kSincLerp;
  throw_invalid("unknown sampling mode '" + name + "' (expected stmc, sinc or sinc-lerp)");
}

const char* sampling_mode_name(SamplingMode mode) {
  switch (mode) {
    case SamplingMode::kStmc:
      return "stmc";
    case SamplingMode::kSinc:
      return "sinc";
    case SamplingMode::kSincLerp:
      return "sinc-lerp";
  }
  return "?";
}

SampleResult sample_timelines(Denoiser& denoiser, const NoiseSchedule& schedule,
                              const std::vector<Plan>& plans, const CropTexts& texts,
                              const BodyPartFeatures& features, NoiseSource& noise,
                              const SamplerOptions& options) {
  if (!std::isfinite(options.guidance)) throw_invalid("guidance must be a finite number");
  const bool sinc = options.mode != SamplingMode::kStmc;
  if (sinc) {
    for (size_t i = 0; i < plans.size(); ++i) {
      bool has_trans = false;
      for (const auto& list : plans[i].bp_trans_info) has_trans = has_trans || !list.empty();
      if (plans[i].n_uncond > 0 || has_trans) {
        throw_invalid(std::string(sampling_mode_name(options.mode)) + " mode: timeline " +
                      std::to_string(i) +
                      " has a plan with transition crops; build it with extend = false, "
                      "uncond = false (SINC)");
      }
    }
  }
  const int n_features = denoiser.n_features();
  const CropLayout layout(plans, features, n_features);
  CropTexts crop_texts = texts;
  if (crop_texts.cond_is_uncond.empty()) crop_texts.cond_is_uncond = layout.is_transition();
  GuidedDenoiser guided(denoiser, crop_texts, layout.lengths(), options.guidance, options.grouping);
  int ddim_steps = options.ddim_steps == 0 ? schedule.timesteps() : options.ddim_steps;
  if (options.solver == Solver::kDdim) ddim_timesteps(schedule.timesteps(), ddim_steps);  // check

  // STMC: one x_t per timeline [S, T, F]; x0 = combine(CFG(crop(x_t))) (stmc_forward).
  // SINC: one x_t per crop [N, Lmax, F]; x0 = CFG(x_t) (p_sample on the crops).
  std::vector<int64_t> shape;
  X0Fn x0_fn;
  if (!sinc) {
    shape = {layout.n_seq(), layout.n_frames(), n_features};
    x0_fn = [&](const torch::Tensor& x, int t) {
      const torch::Tensor crops_x0 = guided(layout.crop(x), t);  // [N, Lmax, F]
      torch::Tensor combined = layout.combine(crops_x0);         // [S, T, F]
      if (options.on_x0) options.on_x0(t, crops_x0, combined);
      return combined;
    };
    if (options.context == CropContext::kOwn) {
      // One flat state: the timeline [S, T, F], then every crop's own state [N, Lmax, F]; the
      // loops update both with the same rule (x0 of the own state: the crop's own prediction).
      const int64_t n_tl = static_cast<int64_t>(layout.n_seq()) * layout.n_frames() * n_features;
      const int64_t n_cr =
          static_cast<int64_t>(layout.n_crops()) * layout.max_crop_length() * n_features;
      const std::vector<int64_t> tl_shape = shape;
      const std::vector<int64_t> cr_shape = {layout.n_crops(), layout.max_crop_length(),
                                             n_features};
      shape = {n_tl + n_cr};
      x0_fn = [&, n_tl, n_cr, tl_shape, cr_shape](const torch::Tensor& state, int t) {
        const torch::Tensor own = state.narrow(0, n_tl, n_cr).view(cr_shape);
        const torch::Tensor crops =
            torch::where(layout.driven(), layout.crop(state.narrow(0, 0, n_tl).view(tl_shape)), own);
        const torch::Tensor crops_x0 = guided(crops, t);    // [N, Lmax, F]
        torch::Tensor combined = layout.combine(crops_x0);  // [S, T, F]
        if (options.on_x0) options.on_x0(t, crops_x0, combined);
        return torch::cat({combined.reshape({-1}), crops_x0.reshape({-1})});
      };
    }
  } else {
    shape = {layout.n_crops(), layout.max_crop_length(), n_features};
    x0_fn = [&](const torch::Tensor& x, int t) {
      torch::Tensor crops_x0 = guided(x, t);  // [N, Lmax, F]
      if (options.on_x0) options.on_x0(t, crops_x0, torch::Tensor());
      return crops_x0;
    };
  }
  torch::Tensor x0 =
      options.solver == Solver::kDdpm
          ? ddpm_sample(schedule, shape, x0_fn, noise, options.noise_scale, options.hooks,
                        options.deterministic_from)
          : ddim_sample(schedule, shape, x0_fn, noise, ddim_steps, options.ddim_eta, options.hooks);
  if (x0.dim() == 1)  // own context: the timeline part of the flat state
    x0 = x0.narrow(0, 0, static_cast<int64_t>(layout.n_seq()) * layout.n_frames() * n_features)
             .view({layout.n_seq(), layout.n_frames(), n_features});
  if (sinc) {
    x0 = layout.combine(x0);  // hard cuts: each frame and body part has exactly one source
    if (options.mode == SamplingMode::kSincLerp) x0 = layout.lerp_transitions(x0);
  }
  SampleResult result;
  result.x0 = x0;  // [S, T, F]
  result.max_t = layout.max_t();
  result.batching = guided.stats();
  return result;
}

}  // namespace stmc::sampler
