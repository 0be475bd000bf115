// Engine: timeline -> plan -> text tokens -> sampler -> unnormalize -> decode (spec §3, §6).
#include "stmc/engine.h"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <memory>

#include "core/malloc_tuning.h"
#include "engine/constraints.h"
#include "engine/torch_runtime.h"
#include "generation/request_text.h"
#include "model/clip_text_encoder.h"
#include "model/glove_text_encoder.h"
#include "model/mdm_denoiser.h"
#include "model/model_file.h"
#include "model/text_encoder.h"
#include "motion/motion_edit.h"
#include "motion/smplrifke.h"
#include "sampler/timeline_sampler.h"
#include "stmc/error.h"

namespace stmc {

namespace {
// Frames on each side of a keyframe over which its pose fades back into the cleaned motion
// (engine::restore_keyframe_poses).
constexpr int kKeyframeRestoreFrames = 4;
// Reconstruction guidance holds the root over the last 1/this of the diffusion steps.
constexpr int kWaypointRootHoldDivisor = 10;
}  // namespace

struct Engine::Impl {
  model::ModelFile file;
  std::unique_ptr<model::MdmModel> model;
  std::unique_ptr<model::TextEncoder> text;
  sampler::NoiseSchedule schedule = sampler::NoiseSchedule::cosine(1);
};

Engine::Engine(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Engine::Engine(Engine&&) noexcept = default;
Engine& Engine::operator=(Engine&&) noexcept = default;
Engine::~Engine() = default;

Engine Engine::load(const std::string& model_path, const std::string& text_table) {
  core::tune_malloc();
  auto impl = std::make_unique<Impl>();
  impl->file = model::ModelFile::load(model_path);
  if (impl->file.features.layout != "smplrifke") {
    throw Error(ErrorCode::kUnsupported, model_path + ": feature layout '" +
                                             impl->file.features.layout +
                                             "' is not supported (only smplrifke)");
  }
  impl->model = model::MdmModel::from_model_file(impl->file, model_path);
  if (!text_table.empty()) {
    impl->text = std::make_unique<model::TableTextEncoder>(model::TextTable::load(text_table));
  } else {
    impl->text = model::embedded_text_encoder(impl->file, model_path);
  }
  if (impl->text->dim() != impl->file.architecture.tx_dim) {
    throw_invalid("text table width " + std::to_string(impl->text->dim()) +
                  " does not match the model's text dim " +
                  std::to_string(impl->file.architecture.tx_dim));
  }
  impl->schedule =
      sampler::NoiseSchedule::cosine(impl->file.diffusion.timesteps, impl->file.diffusion.cosine_s);
  return Engine(std::move(impl));
}

double Engine::fps() const {
  return impl_->file.features.fps;
}
std::vector<std::string> Engine::text_warnings(const Timeline& timeline) const {
  std::vector<std::string> out;
  if (const auto* clip = dynamic_cast<const model::ClipTextEncoder*>(impl_->text.get())) {
    for (const auto& iv : timeline.intervals) {
      const int cut = clip->truncated_tokens(iv.text);
      if (cut > 0)
        out.push_back(
            (iv.location.empty() ? "'" + iv.text + "'" : iv.location + ": '" + iv.text + "'") +
            ": " + std::to_string(cut) +
            " BPE token(s) beyond CLIP's 77-token context are ignored");
    }
    return out;
  }
  const auto* glove = dynamic_cast<const model::GloveTextEncoder*>(impl_->text.get());
  if (glove == nullptr) return out;  // a table rejects unknown texts in generate()
  for (const auto& iv : timeline.intervals) {
    const model::TextReport r = glove->report(iv.text);
    const std::string where =
        iv.location.empty() ? "'" + iv.text + "'" : iv.location + ": '" + iv.text + "'";
    if (!r.unknown.empty()) {
      std::string words;
      for (const auto& w : r.unknown) words += (words.empty() ? "" : ", ") + w;
      out.push_back(where + ": unknown word(s) " + words +
                    " (the model never saw them; they count as one 'unknown' token each)");
    }
    if (r.dropped_words > 0) {
      out.push_back(where + ": " + std::to_string(r.dropped_words) +
                    " word(s) beyond the model's " + std::to_string(glove->max_tokens()) +
                    "-token limit are ignored");
    }
  }
  return out;
}

int Engine::timesteps() const {
  return impl_->schedule.timesteps();
}

double Engine::default_guidance() const {
  return impl_->file.default_guidance();
}

SamplerKind Engine::default_sampler() const {
  const auto& s = impl_->file.sampling.sampler;
  return s ? parse_sampler_kind(*s) : SamplerKind::kDdpm;
}

int Engine::default_switch_t() const {
  return impl_->file.sampling.switch_t.value_or(timesteps() / 2);
}

CropContext Engine::default_context() const {
  const auto& c = impl_->file.sampling.context;
  return c ? parse_crop_context(*c) : CropContext::kShared;
}

int Engine::crop_capacity() const {
  const model::MdmConfig& a = impl_->file.architecture;
  return a.max_len - a.n_info_tokens();
}

GenerationLimits Engine::limits() const {
  GenerationLimits l;
  l.timesteps = timesteps();
  l.default_sampler = default_sampler();
  l.default_switch_t = default_switch_t();
  l.default_guidance = default_guidance();
  l.default_context = default_context();
  l.crop_capacity = crop_capacity();
  l.fps = fps();
  return l;
}

void Engine::validate(const GenerateOptions& options) const {
  validate_generate_options(options, limits());
}

std::vector<Plan> Engine::plan(const std::vector<Timeline>& timelines,
                               const GenerateOptions& options) const {
  return plan_generation(timelines, options, limits());
}

Plan Engine::plan(const Timeline& timeline, const GenerateOptions& options) const {
  return plan(std::vector<Timeline>{timeline}, options).front();
}

std::vector<Motion> Engine::generate(const std::vector<Timeline>& timelines,
                                     const GenerateOptions& options, GenerateStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Plan> plans = plan(timelines, options);
  std::vector<Motion> out = sample(plans, options, stats);
  if (stats != nullptr)  // planning included
    stats->wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

Motion Engine::generate(const Timeline& timeline, const GenerateOptions& options,
                        GenerateStats* stats) {
  return generate(std::vector<Timeline>{timeline}, options, stats).front();
}

Motion Engine::sample(const Plan& plan, const GenerateOptions& options, GenerateStats* stats) {
  return sample(std::vector<Plan>{plan}, options, stats).front();
}

std::vector<Motion> Engine::sample(const std::vector<Plan>& plans, const GenerateOptions& options,
                                   GenerateStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  const GenerationLimits lim = limits();
  validate_generate_options(options, lim);
  if (plans.empty()) throw_invalid("no plan to sample");
  generation::check_seed_count(options, plans.size(), "plans");
  const bool sinc =
      options.mode == GenerationMode::kSinc || options.mode == GenerationMode::kSincLerp;
  for (const Plan& p : plans) {
    if (p.all_intervals.empty()) throw_invalid("a plan without crops (make plans with plan())");
    if (p.extend == sinc || p.uncond == sinc)
      throw_invalid(std::string("a plan made for ") + (sinc ? "STMC" : "SINC") +
                    " cannot be sampled in this mode; plan with the same options");
  }
  const SamplerKind sampler_kind = options.sampler.value_or(lim.default_sampler);
  const int switch_t = options.switch_t.value_or(lim.default_switch_t);
  const double guidance = options.guidance.value_or(lim.default_guidance);
  // Editing and constraints (docs/editing.md), from the timelines the plans were made of
  // (Plan::timeline), checked before any model work too.
  const bool edit = options.edit_base != nullptr;
  if (edit && plans.size() != 1) throw OptionError("edit", "edit one timeline at a time");
  if (!edit && !options.regenerate.empty())
    throw OptionError("regenerate", "there is no base motion to edit (edit)");
  std::vector<engine::ResolvedConstraints> constraints;
  bool any_constraint = false;
  for (size_t i = 0; i < plans.size(); ++i) {
    const Timeline* tl = plans[i].timeline.get();
    if (tl == nullptr) {
      if (edit) throw OptionError("edit", "the plan has no timeline (make plans with plan())");
      constraints.emplace_back();
      continue;
    }
    constraints.push_back(
        engine::resolve_constraints(*tl, plans[i].max_t, fps(), options, edit && i == 0));
    any_constraint = any_constraint || constraints.back().any();
  }
  // The denoiser's GEMM precision (validated above: bf16 only where the CPU has it); its bf16
  // weights are made on the first bf16 request and kept while requests stay bf16.
  const bool bf16 = options.precision == Precision::kBf16;
  if (options.threads > 0) {
    // The fp32 fast forward takes the threads (its own pool, passive waiting); libtorch then
    // runs the sampler's elementwise ops on one. bf16 and the torch path: libtorch's threads.
    const bool fast = !bf16 && model::fast_path_enabled();
    engine::configure_torch_threads(fast ? 1 : options.threads);
    model::set_fast_path_threads(fast ? options.threads : 0);
  }
  if (impl_->model->bf16() != bf16) impl_->model->set_bf16(bf16);

  // Text tokens per crop: the crop's text for cond, "" for uncond (and for transitions, both).
  std::vector<std::string> texts;
  for (const Plan& p : plans) texts.insert(texts.end(), p.texts.begin(), p.texts.end());
  const model::TextTokens cond = impl_->text->encode(texts);
  const model::TextTokens uncond = impl_->text->encode(std::vector<std::string>(texts.size(), ""));
  sampler::CropTexts crop_texts;
  crop_texts.tx = impl_->model->normalize_text(cond.tokens, cond.mask);  // [N, K, D]
  crop_texts.tx_mask = cond.mask;                                        // [N, K]
  crop_texts.tx_uncond = impl_->model->normalize_text(uncond.tokens, uncond.mask);
  crop_texts.tx_uncond_mask = uncond.mask;
  for (const std::string& t : texts) crop_texts.cond_is_uncond.push_back(t.empty());

  sampler::SamplerOptions so;
  so.mode = options.mode == GenerationMode::kSinc       ? sampler::SamplingMode::kSinc
            : options.mode == GenerationMode::kSincLerp ? sampler::SamplingMode::kSincLerp
                                                        : sampler::SamplingMode::kStmc;
  so.solver = is_ddpm(sampler_kind) ? sampler::Solver::kDdpm : sampler::Solver::kDdim;
  if (sampler_kind == SamplerKind::kDdpmTextbook) so.noise_scale = sampler::NoiseScale::kTextbook;
  if (sampler_kind == SamplerKind::kHybrid) so.deterministic_from = switch_t;
  so.context = options.context.value_or(lim.default_context) == CropContext::kOwn
                   ? sampler::CropContext::kOwn
                   : sampler::CropContext::kShared;
  so.ddim_steps = options.steps;
  so.guidance = guidance;
  so.hooks.progress = options.progress;
  so.hooks.cancel = options.cancel;
  if (options.on_prediction) {
    so.on_x0 = [&](int t, const torch::Tensor& crops_x0, const torch::Tensor& combined_x0) {
      const torch::Tensor c = impl_->model->unnormalize_motion(crops_x0).contiguous();  // [N,L,F]
      const int64_t n_feat = c.size(2);
      int64_t row = 0;
      for (size_t i = 0; i < plans.size(); ++i) {
        for (size_t k = 0; k < plans[i].all_intervals.size(); ++k, ++row) {
          CropPrediction p;
          p.t = t;
          p.timeline = static_cast<int>(i);
          p.crop = static_cast<int>(k);
          p.text = plans[i].texts[k];
          p.start = plans[i].all_intervals[k].start;
          p.n_frames = plans[i].all_intervals[k].length();
          p.n_features = static_cast<int>(n_feat);
          p.x0 = c[row].data_ptr<float>();
          options.on_prediction(p);
        }
      }
      if (!combined_x0.defined()) return;
      const torch::Tensor m = impl_->model->unnormalize_motion(combined_x0).contiguous();
      for (size_t i = 0; i < plans.size(); ++i) {
        CropPrediction p;
        p.t = t;
        p.timeline = static_cast<int>(i);
        p.crop = -1;
        p.n_frames = plans[i].max_t;
        p.n_features = static_cast<int>(n_feat);
        p.x0 = m[static_cast<int64_t>(i)].data_ptr<float>();
        options.on_prediction(p);
      }
    };
  }
  // One stream for the batch, or (GenerateOptions::seeds) one per timeline; `salt` makes a
  // stream of its own from the same seeds.
  const auto make_noise = [&options](sampler::NoiseKind kind,
                                     uint64_t salt) -> std::unique_ptr<sampler::NoiseSource> {
    if (options.seeds.empty()) return sampler::make_noise_source(kind, options.seed ^ salt);
    std::vector<uint64_t> seeds;
    for (const uint64_t s : options.seeds) seeds.push_back(s ^ salt);
    return sampler::make_batch_noise(kind, seeds);
  };
  std::unique_ptr<sampler::NoiseSource> noise = make_noise(
      options.reference_noise ? sampler::NoiseKind::kGolden : sampler::NoiseKind::kGaussian, 0);
  // Inpainting draws from a stream of its own, so the sampler's draws are unchanged.
  std::unique_ptr<sampler::NoiseSource> impute_noise_source =
      make_noise(sampler::NoiseKind::kGaussian, 0x5EED0ED17ull);
  sampler::NoiseSource& impute_noise = *impute_noise_source;
  // Normalizer constants of the root features, for the waypoint guidance.
  const int64_t n_feat = impl_->model->n_features();
  const torch::Tensor norm_mean = impl_->model->unnormalize_motion(torch::zeros({n_feat}));
  const torch::Tensor norm_scale =
      impl_->model->unnormalize_motion(torch::ones({n_feat})) - norm_mean;
  if (any_constraint) {
    int n_frames = 0;
    for (const Plan& p : plans) n_frames = std::max(n_frames, p.max_t);
    const int64_t S = static_cast<int64_t>(plans.size());
    torch::Tensor known = torch::zeros({S, n_frames, n_feat});
    torch::Tensor weight = torch::zeros({S, n_frames, n_feat});
    bool any_known = false;
    for (int64_t i = 0; i < S; ++i) {
      const engine::ResolvedConstraints& rc = constraints[i];
      if (rc.base != nullptr) {
        const int nb = rc.base->n_frames;
        const torch::Tensor bf = torch::from_blob(const_cast<double*>(rc.base_feats.data()),
                                                  {nb, n_feat}, torch::kFloat64)
                                     .to(torch::kFloat32);
        known[i].narrow(0, 0, nb).copy_(impl_->model->normalize_motion(bf));
        const torch::Tensor hold =
            torch::from_blob(const_cast<float*>(rc.hold.data()), {rc.max_t, 1}, torch::kFloat32);
        weight[i].narrow(0, 0, rc.max_t).copy_(hold.expand({rc.max_t, n_feat}));
        any_known = true;
      }
      for (const engine::ResolvedKeyframe& k : rc.keyframes) {
        const torch::Tensor v = impl_->model->normalize_motion(
            torch::tensor(k.values, torch::kFloat64).to(torch::kFloat32));
        const torch::Tensor idx =
            torch::tensor(std::vector<int64_t>(k.features.begin(), k.features.end()));
        // Held at the frame and, fading, over the frames around it: the model does not take up
        // a pose that only one frame of x_t shows (its neighbours pop around it).
        const int spread = static_cast<int>(std::lround(options.keyframe_spread_s * fps()));
        for (int d = -spread; d <= spread; ++d) {
          const int f = k.frame + d;
          if (f < 0 || f >= rc.max_t) continue;
          const float w = 1.0f - static_cast<float>(std::abs(d)) / static_cast<float>(spread + 1);
          const torch::Tensor cur = weight[i][f].index_select(0, idx);
          const torch::Tensor take = cur < w;  // a nearer keyframe, or the base, wins
          known[i][f].index_copy_(
              0, idx, torch::where(take, v.index_select(0, idx), known[i][f].index_select(0, idx)));
          weight[i][f].index_copy_(0, idx, torch::where(take, torch::full_like(cur, w), cur));
        }
        any_known = true;
      }
    }
    if (any_known) {
      so.imputation.known = known;
      so.imputation.weight = weight;
      so.imputation.noise = &impute_noise;
    }
    for (const auto& rc : constraints) so.loop.push_back(rc.loop);
    so.loop_frames = std::max(1, static_cast<int>(std::lround(options.loop_seconds * fps())));
    bool any_waypoint = false;
    for (const auto& rc : constraints) any_waypoint = any_waypoint || !rc.waypoints.empty();
    // Reconstruction guidance for the user's waypoints; an edit's window ends alone (anchors)
    // keep the projection, which the seam measurements were made with (docs/results.md).
    const bool any_user_waypoint =
        std::any_of(constraints.begin(), constraints.end(),
                    [](const engine::ResolvedConstraints& rc) { return rc.any_user_waypoint(); });
    if (any_user_waypoint && options.waypoint_method == WaypointMethod::kReconstruction) {
      so.state_guidance.loss = [&](const torch::Tensor& x0) {
        return engine::waypoint_loss(x0, constraints, norm_mean, norm_scale);
      };
      so.state_guidance.strength = options.waypoint_strength;
    }
    if (any_waypoint) {
      // Reconstruction: over the last tenth of the diffusion steps the root features are the
      // last projected ones; the model's own root drifts from the path there (measured:
      // docs/editing.md), and following it would make the projection move the root again.
      const int hold_below =
          so.state_guidance.loss ? impl_->schedule.timesteps() / kWaypointRootHoldDivisor : 0;
      so.guide_x0 = [&, hold_below, last = std::make_shared<torch::Tensor>()](
                        int t, const torch::Tensor& x0) {
        if (options.waypoint_method == WaypointMethod::kGradient)
          return engine::guide_waypoints(x0, constraints, norm_mean, norm_scale,
                                         options.waypoint_steps);
        torch::Tensor in = x0;
        if (t < hold_below && last->defined()) {
          in = x0.clone();
          in.narrow(2, motion::smplrifke::kVelXY, 3)
              .copy_(last->narrow(2, motion::smplrifke::kVelXY, 3));
        }
        *last = engine::project_waypoints(in, constraints, norm_mean, norm_scale, 1.0);
        return *last;
      };
    }
  }
  const sampler::SampleResult r =
      sampler::sample_timelines(*impl_->model, impl_->schedule, plans, crop_texts,
                                sampler::smplrifke_body_part_features(), *noise, so);

  const torch::Tensor x = impl_->model->unnormalize_motion(r.x0).contiguous();  // [S, T, F]
  std::vector<Motion> out;
  std::vector<ConstraintReport> reports(plans.size());
  std::vector<Motion> kept;  // per motion: the spliced motion whose kept frames are restored
  for (size_t i = 0; i < plans.size(); ++i) {
    const torch::Tensor seq = x[static_cast<int64_t>(i)].narrow(0, 0, r.max_t[i]).contiguous();
    if (!constraints[i].any()) {
      out.push_back(motion::smplrifke::decode_motion(
          seq.data_ptr<float>(), r.max_t[i], motion::smplrifke::kExtractJointsFirstAngle, fps()));
      continue;
    }
    out.push_back(
        engine::finish_constrained(seq.data_ptr<float>(), constraints[i], fps(), &reports[i]));
    if (constraints[i].base != nullptr) {
      kept.resize(plans.size());
      kept[i] = out.back();
    }
  }
  // The clean-up (docs/cleanup.md): one skeleton and held foot contacts, after sampling. An
  // edit's kept frames are put back afterwards: they are the base's, byte for byte.
  std::vector<CleanupReport> cleanup;
  if (options.cleanup) {
    for (size_t i = 0; i < out.size(); ++i) {
      // Keyframes stay exact: their poses are restored after the clean-up, on the (first)
      // keyframe's own skeleton, so its joints land where it put them.
      CleanupOptions co = options.cleanup_options;
      co.wrap = co.wrap || constraints[i].loop;  // a loop's smoothing and contacts wrap
      // User waypoints moved the pelvis off the legs' own path: hold the feet through it.
      if (constraints[i].any_user_waypoint())
        co.max_hold_shift = std::max(co.max_hold_shift, options.waypoint_hold_shift);
      if (!constraints[i].keyframes.empty() && !co.bone_lengths &&
          co.skeleton == SkeletonSource::kRotations)
        co.bone_lengths = constraints[i].keyframes.front().bones;
      cleanup.push_back(clean_motion(out[i], co));
      if (!constraints[i].keyframes.empty())
        engine::restore_keyframe_poses(out[i], constraints[i], kKeyframeRestoreFrames);
    }
  }
  for (size_t i = 0; i < plans.size(); ++i) {
    if (i < kept.size() && kept[i].n_frames > 0)
      engine::restore_kept_frames(out[i], kept[i], constraints[i].spans);
    if (constraints[i].any()) engine::measure_constraints(out[i], constraints[i], &reports[i]);
  }
  if (stats != nullptr) {
    stats->cleanup = std::move(cleanup);
    stats->constraints = std::move(reports);
    stats->steps = generation_steps(options, lim);
    stats->forwards_per_step = r.batching.forwards;
    stats->padding_waste = r.batching.waste();
    stats->wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return out;
}

}  // namespace stmc
