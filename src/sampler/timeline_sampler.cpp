#include "sampler/timeline_sampler.h"

#include <algorithm>
#include <cmath>
#include <memory>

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

namespace {

// The wrap crops of looped timelines: per looped timeline the rows [m − h, m) then [0, h) of the
// flattened state, and each row's blend weight (largest at the seam).
struct LoopCrops {
  std::vector<int> lengths;  // 2h per looped timeline
  torch::Tensor src;         // [n_loop * Lmax] int64 rows of x.view(S * T, F)
  torch::Tensor dst;         // [R] int64 rows written (valid ones only)
  torch::Tensor dst_pos;     // [R] int64 rows of the flattened wrap batch
  torch::Tensor weight;      // [R, 1] float32
  int l_max = 0;
};

LoopCrops make_loop_crops(const std::vector<bool>& loop, const std::vector<int>& max_t,
                          int n_frames, int loop_frames) {
  LoopCrops c;
  std::vector<std::pair<int, int>> seqs;  // (seq, h)
  for (size_t i = 0; i < loop.size(); ++i) {
    if (!loop[i]) continue;
    const int h = std::max(1, std::min(loop_frames, max_t[i] / 2));
    seqs.emplace_back(static_cast<int>(i), h);
    c.lengths.push_back(2 * h);
    c.l_max = std::max(c.l_max, 2 * h);
  }
  std::vector<int64_t> src, dst, pos;
  std::vector<float> w;
  for (size_t k = 0; k < seqs.size(); ++k) {
    const auto [seq, h] = seqs[k];
    const int m = max_t[seq];
    for (int p = 0; p < c.l_max; ++p) {
      if (p >= 2 * h) {
        src.push_back(0);  // padding, masked by the crop length
        continue;
      }
      const int frame = p < h ? m - h + p : p - h;
      const int64_t row = static_cast<int64_t>(seq) * n_frames + frame;
      src.push_back(row);
      dst.push_back(row);
      pos.push_back(static_cast<int64_t>(k) * c.l_max + p);
      const int d = p < h ? h - 1 - p : p - h;  // frames from the seam
      w.push_back(static_cast<float>(h - d) / static_cast<float>(h + 1));
    }
  }
  c.src = torch::tensor(src, torch::kInt64);
  c.dst = torch::tensor(dst, torch::kInt64);
  c.dst_pos = torch::tensor(pos, torch::kInt64);
  c.weight = torch::tensor(w, torch::kFloat32).unsqueeze(1);
  return c;
}

// GenerateOptions::seeds (BatchNoise): where each timeline's draw alone sits in a draw of the
// batch's state. Alone, a timeline's state is its frames [1, max_t, F] (timelines), its crops
// [n_i, its longest crop, F] (crops), or both, flat, frames first (the own context).
enum class StatePart { kTimelines, kCrops, kBoth };

std::vector<TimelineNoiseLayout> noise_layout(const CropLayout& layout, int64_t f, StatePart part) {
  const int64_t n_seq = layout.n_seq(), n_frames = layout.n_frames();
  const int64_t l_max = layout.max_crop_length();
  const int64_t n_tl = n_seq * n_frames * f;
  std::vector<TimelineNoiseLayout> out(static_cast<size_t>(n_seq));
  for (int64_t i = 0; i < n_seq; ++i) {
    TimelineNoiseLayout& l = out[static_cast<size_t>(i)];
    int64_t a = 0;
    if (part != StatePart::kCrops) {
      const int64_t len = layout.max_t()[static_cast<size_t>(i)] * f;
      l.runs.push_back({0, i * n_frames * f, len});
      a = len;
    }
    if (part != StatePart::kTimelines) {
      const int c0 = layout.offsets()[static_cast<size_t>(i)];
      const int c1 = i + 1 < static_cast<int64_t>(layout.offsets().size())
                         ? layout.offsets()[static_cast<size_t>(i) + 1]
                         : layout.n_crops();
      int64_t li = 0;
      for (int c = c0; c < c1; ++c) li = std::max<int64_t>(li, layout.lengths()[c]);
      const int64_t base = part == StatePart::kBoth ? n_tl : 0;
      for (int c = c0; c < c1; ++c)
        l.runs.push_back({a + (c - c0) * li * f, base + c * l_max * f, li * f});
      a += (c1 - c0) * li * f;
    }
    l.alone_numel = a;
  }
  return out;
}

}  // namespace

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

  bool any_loop = false;
  for (bool l : options.loop) any_loop = any_loop || l;
  if (sinc && (any_loop || options.guide_x0 || options.state_guidance.loss)) {
    throw_invalid(std::string(sampling_mode_name(options.mode)) +
                  " mode: loops and root waypoints need the STMC sampler (mode stmc, onetext or "
                  "singletrack)");
  }
  if (!options.loop.empty() && options.loop.size() != plans.size())
    throw_invalid("sampler: loop must have one entry per timeline");
  if (any_loop && options.loop_frames < 1) throw_invalid("sampler: loop_frames must be >= 1");
  const Imputation& imp = options.imputation;
  const std::vector<int64_t> seq_shape = {layout.n_seq(), layout.n_frames(), n_features};
  if (imp.defined()) {
    if (imp.known.sizes() != seq_shape || imp.weight.sizes() != seq_shape)
      throw_invalid("inpainting: known values and weights must be [" +
                    std::to_string(layout.n_seq()) + ", " + std::to_string(layout.n_frames()) +
                    ", " + std::to_string(n_features) + "]");
    if (imp.noise == nullptr) throw_invalid("inpainting: no noise source");
  }
  // The wrap crops of looped timelines: the empty text in both passes, one forward.
  LoopCrops loops;
  std::unique_ptr<GuidedDenoiser> wrap;
  if (any_loop) {
    loops = make_loop_crops(options.loop, layout.max_t(), layout.n_frames(), options.loop_frames);
    const int64_t n_loop = static_cast<int64_t>(loops.lengths.size());
    CropTexts wt;
    const torch::Tensor row = torch::zeros({n_loop}, torch::kInt64);
    wt.tx = crop_texts.tx_uncond.defined() ? crop_texts.tx_uncond.index_select(0, row)
                                           : crop_texts.tx.index_select(0, row);
    wt.tx_mask = crop_texts.tx_uncond.defined() ? crop_texts.tx_uncond_mask.index_select(0, row)
                                                : crop_texts.tx_mask.index_select(0, row);
    wt.tx_uncond = wt.tx;
    wt.tx_uncond_mask = wt.tx_mask;
    wt.cond_is_uncond.assign(static_cast<size_t>(n_loop), true);
    wrap = std::make_unique<GuidedDenoiser>(denoiser, wt, loops.lengths, options.guidance,
                                            options.grouping);
  }

  // STMC: one x_t per timeline [S, T, F]; x0 = combine(CFG(crop(x_t))) (stmc_forward).
  // SINC: one x_t per crop [N, Lmax, F]; x0 = CFG(x_t) (p_sample on the crops).
  std::vector<int64_t> shape;
  X0Fn x0_fn;
  X0Fn differentiable_x0;  // STMC: the state -> the combined x0 [S, T, F], with autograd
  // Own context (STMC): one flat state, the timeline [S, T, F] then every crop's own state
  // [N, Lmax, F]; the loops update both with the same rule (the own state's x0 is the crop's own
  // prediction). Everything else (loop crops, guidance, imputation) sees the timeline part.
  const bool own_context = !sinc && options.context == CropContext::kOwn;
  const int64_t n_tl = static_cast<int64_t>(layout.n_seq()) * layout.n_frames() * n_features;
  const int64_t n_cr =
      static_cast<int64_t>(layout.n_crops()) * layout.max_crop_length() * n_features;
  const std::vector<int64_t> cr_shape = {layout.n_crops(), layout.max_crop_length(), n_features};
  if (!sinc) {
    shape = own_context ? std::vector<int64_t>{n_tl + n_cr} : seq_shape;
    // The loop crops blended into the combine [S, T, F] (differentiable: through autograd).
    auto blend_wrap = [&](const torch::Tensor& x, const torch::Tensor& combined, int t,
                          bool differentiable) {
      if (!wrap) return combined;
      const int64_t f = n_features;
      const int64_t n_loop = static_cast<int64_t>(loops.lengths.size());
      const torch::Tensor xf = x.reshape({-1, f});
      const torch::Tensor wx = xf.index_select(0, loops.src).view({n_loop, loops.l_max, f});
      const torch::Tensor wx0 =
          (*wrap)(wx, t, differentiable).reshape({-1, f}).index_select(0, loops.dst_pos);
      const torch::Tensor flat = combined.reshape({-1, f});
      const torch::Tensor cur = flat.index_select(0, loops.dst);
      return flat.index_copy(0, loops.dst, cur + loops.weight * (wx0 - cur)).view(combined.sizes());
    };
    // The crops' predictions -> the timeline's x0: the combine, the loop crops, the guidance.
    auto finish = [&, blend_wrap](const torch::Tensor& x, const torch::Tensor& crops_x0, int t) {
      torch::Tensor combined = blend_wrap(x, layout.combine(crops_x0), t, false);  // [S, T, F]
      if (options.guide_x0) combined = options.guide_x0(t, combined);
      if (options.on_x0) options.on_x0(t, crops_x0, combined);
      return combined;
    };
    // The timeline part of a state, and what the crops read from it: their crops of the
    // timeline where they drive it and (own context) their own state elsewhere.
    auto timeline_of = [&](const torch::Tensor& state) {
      return own_context ? state.narrow(0, 0, n_tl).view(seq_shape) : state;
    };
    auto crops_of = [&, timeline_of](const torch::Tensor& state) {
      const torch::Tensor c = layout.crop(timeline_of(state));
      return own_context
                 ? torch::where(layout.driven(), c, state.narrow(0, n_tl, n_cr).view(cr_shape))
                 : c;
    };
    // The model's combined x0 of a state, differentiable in it (reconstruction guidance).
    differentiable_x0 = [&, blend_wrap, timeline_of, crops_of](const torch::Tensor& state, int t) {
      return blend_wrap(timeline_of(state),
                        layout.combine_differentiable(guided(crops_of(state), t, true)), t, true);
    };
    if (!own_context) {
      x0_fn = [&, finish, crops_of](const torch::Tensor& x, int t) {
        return finish(x, guided(crops_of(x), t), t);  // [S, T, F]
      };
    } else {
      x0_fn = [&, finish, timeline_of, crops_of](const torch::Tensor& state, int t) {
        const torch::Tensor crops_x0 = guided(crops_of(state), t);
        return torch::cat(
            {finish(timeline_of(state), crops_x0, t).reshape({-1}), crops_x0.reshape({-1})});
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
  LoopHooks hooks = options.hooks;
  torch::Tensor known, weight;  // in the state's layout: [S, T, F] or, SINC, [N, Lmax, F]
  if (imp.defined()) {
    known = sinc ? layout.crop(imp.known) : imp.known.to(torch::kFloat32);
    weight = sinc ? layout.crop(imp.weight) : imp.weight.to(torch::kFloat32);
    const std::vector<double>& ac = schedule.alphas_cumprod();
    const std::vector<int64_t> imp_shape = own_context ? seq_shape : shape;
    hooks.impute = [&, imp_shape](int t, const torch::Tensor& state) {
      const torch::Tensor noisy = static_cast<float>(std::sqrt(ac[t])) * known +
                                  static_cast<float>(std::sqrt(1.0 - ac[t])) *
                                      draw_noise(*imp.noise, imp_shape);  // q(x_t | known)
      if (!own_context) return state + weight * (noisy - state);
      const torch::Tensor x = state.narrow(0, 0, n_tl).view(seq_shape);
      return torch::cat({(x + weight * (noisy - x)).reshape({-1}), state.narrow(0, n_tl, n_cr)});
    };
  }
  const StateGuidance& sg = options.state_guidance;
  if (sg.loss) {
    if (!(sg.strength > 0.0) || !std::isfinite(sg.strength))
      throw_invalid("reconstruction guidance: strength must be > 0");
    hooks.impute = [&, before = hooks.impute](int t, const torch::Tensor& state) {
      torch::Tensor s = before ? before(t, state) : state;
      torch::AutoGradMode grad_mode(true);  // the loops run under NoGradGuard
      const torch::Tensor xs = s.detach().requires_grad_(true);
      const torch::Tensor loss = sg.loss(differentiable_x0(xs, t));
      const double l = loss.item<double>();
      if (!(l > 0.0) || !std::isfinite(l)) return s;
      const torch::Tensor g = torch::autograd::grad({loss}, {xs})[0];
      const double g2 = g.square().sum().item<double>();
      if (!(g2 > 0.0) || !std::isfinite(g2)) return s;
      return (s - static_cast<float>(sg.strength * l / g2) * g).detach();
    };
  }
  // Per-timeline noise streams (GenerateOptions::seeds): each timeline's draw alone, put in
  // its places of the batch's draws, so it gets the noise it gets when sampled alone.
  if (auto* batch_noise = dynamic_cast<BatchNoise*>(&noise)) {
    batch_noise->set_layout(shape, noise_layout(layout, n_features,
                                                sinc          ? StatePart::kCrops
                                                : own_context ? StatePart::kBoth
                                                              : StatePart::kTimelines));
  }
  if (imp.defined()) {
    if (auto* batch_noise = dynamic_cast<BatchNoise*>(imp.noise)) {
      batch_noise->set_layout(
          own_context ? seq_shape : shape,
          noise_layout(layout, n_features, sinc ? StatePart::kCrops : StatePart::kTimelines));
    }
  }
  torch::Tensor x0 =
      options.solver == Solver::kDdpm
          ? ddpm_sample(schedule, shape, x0_fn, noise, options.noise_scale, hooks,
                        options.deterministic_from)
          : ddim_sample(schedule, shape, x0_fn, noise, ddim_steps, options.ddim_eta, hooks);
  if (own_context) x0 = x0.narrow(0, 0, n_tl).view(seq_shape);  // the timeline part
  if (sinc) {
    x0 = layout.combine(x0);  // hard cuts: each frame and body part has exactly one source
    if (options.mode == SamplingMode::kSincLerp) x0 = layout.lerp_transitions(x0);
  }
  if (imp.defined()) x0 = torch::lerp(x0, imp.known.to(torch::kFloat32), imp.weight);
  SampleResult result;
  result.x0 = x0;  // [S, T, F]
  result.max_t = layout.max_t();
  result.batching = guided.stats();
  return result;
}

}  // namespace stmc::sampler
