// The sampler against fake denoisers with known outputs: the combine, the batching, the loops.
#include "sampler/timeline_sampler.h"

#include <gtest/gtest.h>

#include <atomic>
#include <map>

#include "sampler_fixtures.h"
#include "stmc/error.h"

using namespace stmc;
using namespace stmc::sampler;
using stmc::test::kFeatures;

namespace {

const NoiseSchedule& schedule() {
  static const NoiseSchedule s = NoiseSchedule::cosine(100);
  return s;
}

bool is_arm_feature(const BodyPartFeatures& f, int feat) {
  for (int bp : {0, 1}) {
    for (int i : f[bp]) {
      if (i == feat) return true;
    }
  }
  return false;
}

float max_abs_diff(const torch::Tensor& a, const torch::Tensor& b) {
  return (a - b).abs().max().item<float>();
}

// Per crop: token 0 = a value, token dim 1 = the crop index (for "perfect" denoisers).
CropTexts indexed_texts(const std::vector<float>& values, float uncond) {
  CropTexts t = test::constant_texts(values, uncond);
  for (int64_t k = 0; k < t.tx.size(0); ++k) {
    t.tx[k][0][1] = static_cast<float>(k);
    t.tx_uncond[k][0][1] = static_cast<float>(k);
  }
  return t;
}

}  // namespace

TEST(CropLayout, CombineOfCropsIsTheIdentityWithNetWeightOne) {
  const auto features = test::load_bp_features();
  const CropLayout layout({test::circle_arms_plan(), test::single_text_plan(50)}, features,
                          kFeatures);
  EXPECT_EQ(layout.n_frames(), 160);
  EXPECT_EQ(layout.n_crops(), 5);
  EXPECT_EQ(layout.offsets(), (std::vector<int>{0, 4}));
  EXPECT_EQ(layout.is_transition(), (std::vector<bool>{false, false, true, true, false}));
  const torch::Tensor x = torch::randn({2, 160, kFeatures});  // [S, T, F]
  const torch::Tensor crops = layout.crop(x);                 // [N, Lmax, F]
  ASSERT_EQ(crops.sizes(), (std::vector<int64_t>{5, 160, kFeatures}));
  EXPECT_EQ(max_abs_diff(crops[1].narrow(0, 0, 70), x[0].narrow(0, 35, 70)), 0.0f);
  EXPECT_EQ(crops[1].narrow(0, 70, 90).abs().max().item<float>(), 0.0f);  // padding
  const torch::Tensor back = layout.combine(crops);
  EXPECT_LT(max_abs_diff(back[0], x[0]), 1e-5);
  EXPECT_LT(max_abs_diff(back[1].narrow(0, 0, 50), x[1].narrow(0, 0, 50)), 1e-6);
  EXPECT_EQ(back[1].narrow(0, 50, 110).abs().max().item<float>(), 0.0f);  // >= max_t
}

// The differentiable combine is the fast one's sum, and carries gradients back to the crops.
TEST(CropLayout, DifferentiableCombineEqualsTheLoop) {
  const auto features = test::load_bp_features();
  const CropLayout layout({test::circle_arms_plan(), test::single_text_plan(50)}, features,
                          kFeatures);
  const torch::Tensor crops = layout.crop(torch::randn({2, 160, kFeatures}));
  const torch::Tensor fast = layout.combine(crops);
  torch::AutoGradMode grad_mode(true);
  const torch::Tensor leaf = crops.clone().requires_grad_(true);
  const torch::Tensor diff = layout.combine_differentiable(leaf);
  EXPECT_LT(max_abs_diff(diff.detach(), fast), 1e-5);
  const torch::Tensor g = torch::autograd::grad({diff.sum()}, {leaf})[0];
  // d(sum)/d(crop entry) is the entry's net weight: 1 where a text drives it, 0 on padding.
  EXPECT_EQ(g[0][0][0].item<float>(), 1.0f);
  EXPECT_EQ(g[4].narrow(0, 50, 110).abs().max().item<float>(), 0.0f);
}

// Reconstruction guidance: the state moves along the loss's gradient through the denoiser, so
// the final x0 meets a target the denoiser alone misses; refused in SINC modes, and a denoiser
// without a differentiable forward says so.
TEST(TimelineSampler, ReconstructionGuidanceReachesTheLossThroughTheDenoiser) {
  const auto features = test::load_bp_features();
  const std::vector<Plan> plans = {test::circle_arms_plan()};
  const CropTexts texts = test::constant_texts({1, 2, 0.5f, 0.5f}, 0.5f);
  // The target: feature 3's mean over frames 20..60 at 4 (the denoiser's own x0 is near 1).
  const auto loss = [](const torch::Tensor& x0) {
    return (x0[0].narrow(0, 20, 40).select(1, 3).mean() - 4.0).square();
  };
  double miss[2] = {0, 0};
  for (int guided = 0; guided < 2; ++guided) {
    test::MixingDenoiser den;
    SamplerOptions opt;
    opt.solver = Solver::kDdim;
    opt.ddim_steps = 20;
    if (guided) opt.state_guidance.loss = loss;
    GoldenNoise noise(1);
    const SampleResult r = sample_timelines(den, schedule(), plans, texts, features, noise, opt);
    miss[guided] = loss(r.x0).item<double>();
    EXPECT_EQ(den.grad_calls > 0, guided == 1);
  }
  EXPECT_GT(miss[0], 1.0);
  EXPECT_LT(miss[1], 0.05 * miss[0]) << "unguided " << miss[0];

  SamplerOptions sinc;
  sinc.mode = SamplingMode::kSinc;
  sinc.state_guidance.loss = loss;
  test::MixingDenoiser den;
  GoldenNoise noise(1);
  EXPECT_THROW(sample_timelines(den, schedule(), {test::circle_arms_sinc_plan()},
                                test::constant_texts({1, 2}, 0.5f), features, noise, sinc),
               Error);
  test::ConstantDenoiser flat;
  SamplerOptions opt;
  opt.state_guidance.loss = loss;
  try {
    sample_timelines(flat, schedule(), plans, texts, features, noise, opt);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kUnsupported);
    EXPECT_NE(std::string(e.what()).find("differentiable"), std::string::npos) << e.what();
  }
}

// A denoiser returning a constant per crop: wherever one text covers a body part the output is
// that constant; in a transition window it is text A + text B − transition (spec §3 step 4).
TEST(TimelineSampler, StmcCombineIsExactWithConstantCrops) {
  const auto features = test::load_bp_features();
  const std::vector<Plan> plans = {test::circle_arms_plan(), test::single_text_plan(50)};
  for (double w : {1.0, 2.5}) {
    test::ConstantDenoiser den;
    // Crops: walk 1, raise 2, transitions "" (value = uncond 0.5), second timeline 3.
    const CropTexts texts = test::constant_texts({1, 2, 0.5f, 0.5f, 3}, 0.5f);
    SamplerOptions opt;
    opt.guidance = w;
    GoldenNoise noise(1);
    const SampleResult r = sample_timelines(den, schedule(), plans, texts, features, noise, opt);
    ASSERT_EQ(r.x0.sizes(), (std::vector<int64_t>{2, 160, kFeatures}));
    EXPECT_EQ(r.max_t, (std::vector<int>{160, 50}));
    const auto cfg = [&](float c) { return static_cast<float>(0.5 + w * (c - 0.5)); };
    const float walk = cfg(1), raise = cfg(2), trans = 0.5f, other = cfg(3);
    const auto x = r.x0.accessor<float, 3>();
    int bad = 0;
    for (int t = 0; t < 160; ++t) {
      for (int f = 0; f < kFeatures; ++f) {
        float want = walk;
        if (is_arm_feature(features, f)) {
          if (t >= 35 && t < 45)
            want = walk + raise - trans;
          else if (t >= 45 && t < 95)
            want = raise;
          else if (t >= 95 && t < 105)
            want = walk + raise - trans;
        }
        bad += x[0][t][f] != want;
        bad += x[1][t][f] != (t < 50 ? other : 0.0f);
      }
    }
    EXPECT_EQ(bad, 0) << "guidance " << w;
    // CFG in one forward per length group; transitions run once (not twice).
    EXPECT_EQ(r.batching.real_frames,
              w == 1.0 ? 160 + 70 + 10 + 10 + 50 : 2 * (160 + 70 + 50) + 10 + 10);
    EXPECT_EQ(den.calls, 100 * r.batching.forwards);
  }
}

// A perfect denoiser (returns the crop of a fixed target X whatever x_t) with zero noise after
// x_T: DDPM ends at X, since x0 = combine(crops of X) = X and coef1[0] = 1, coef2[0] = 0.
TEST(TimelineSampler, ZeroNoiseDdpmAndDdimWithAPerfectDenoiserReachTheTarget) {
  const auto features = test::load_bp_features();
  const std::vector<Plan> plans = {test::circle_arms_plan(), test::single_text_plan(50)};
  const CropLayout layout(plans, features, kFeatures);
  torch::Tensor target = torch::randn({2, 160, kFeatures});
  target[1].narrow(0, 50, 110).zero_();
  const torch::Tensor target_crops = layout.crop(target);  // [N, Lmax, F]
  struct Perfect : Denoiser {
    torch::Tensor crops;
    torch::Tensor forward(const DenoiserInput& in) override {
      const torch::Tensor k = in.tx.select(1, 0).select(1, 1).to(torch::kInt64);  // [B]
      return crops.index_select(0, k).narrow(1, 0, in.x.size(1));
    }
    int n_features() const override { return kFeatures; }
  } den;
  den.crops = target_crops;
  for (Solver solver : {Solver::kDdpm, Solver::kDdim}) {
    SamplerOptions opt;
    opt.solver = solver;
    opt.ddim_steps = 10;
    torch::Tensor last;
    opt.hooks.on_step = [&](int, const torch::Tensor& x) { last = x.clone(); };
    test::RecordingNoise noise(true);
    const auto r = sample_timelines(den, schedule(), plans, indexed_texts({1, 2, 0, 0, 3}, 0),
                                    features, noise, opt);
    EXPECT_LT(max_abs_diff(r.x0, target), 1e-5);
    EXPECT_LT(max_abs_diff(last, target), 1e-5) << "final x_{-1}";
    EXPECT_EQ(noise.draws(), solver == Solver::kDdpm ? 101 : 1);
  }
}

TEST(TimelineSampler, ResultsDoNotDependOnGroupingOrTransitionDedup) {
  const auto features = test::load_bp_features();
  for (SamplingMode mode : {SamplingMode::kStmc, SamplingMode::kSinc}) {
    const std::vector<Plan> plans =
        mode == SamplingMode::kStmc
            ? std::vector<Plan>{test::circle_arms_plan(), test::single_text_plan(50)}
            : std::vector<Plan>{test::circle_arms_sinc_plan(), test::single_text_plan(50)};
    const int n = mode == SamplingMode::kStmc ? 5 : 3;
    std::vector<float> vals;
    for (int k = 0; k < n; ++k) vals.push_back(0.3f * k - 0.4f);
    // Transition crops carry the empty text in both passes.
    if (mode == SamplingMode::kStmc) vals[2] = vals[3] = -0.2f;
    const NoiseSchedule short_schedule = NoiseSchedule::cosine(20);
    torch::Tensor ref;
    int variant = 0;
    struct Variant {
      GroupingPolicy policy;
      int max_groups;
      bool dedup;
    };
    const Variant variants[] = {{GroupingPolicy::kSingleBatch, 1, false},
                                {GroupingPolicy::kSingleBatch, 1, true},
                                {GroupingPolicy::kByLength, 2, true},
                                {GroupingPolicy::kByLength, 4, false}};
    for (const Variant& v : variants) {
      test::MixingDenoiser den;
      CropTexts texts = test::constant_texts(vals, -0.2f);
      if (!v.dedup) texts.cond_is_uncond.assign(n, false);
      SamplerOptions opt;
      opt.mode = mode;
      opt.grouping = {v.policy, v.max_groups, 0};
      GoldenNoise noise(5);
      const auto r = sample_timelines(den, short_schedule, plans, texts, features, noise, opt);
      if (!ref.defined()) {
        ref = r.x0;
        EXPECT_EQ(r.batching.forwards, 1);
      } else {
        EXPECT_LT(max_abs_diff(r.x0, ref), 1e-5) << "variant " << variant;
      }
      if (v.max_groups == 4) {
        EXPECT_GE(r.batching.forwards, 2);
      }
      ++variant;
    }
    EXPECT_GT(ref.abs().max().item<float>(), 0.1f);
  }
}

TEST(TimelineSampler, NoiseShapesPerMode) {
  const auto features = test::load_bp_features();
  test::ConstantDenoiser den;
  {
    test::RecordingNoise noise(false);
    sample_timelines(den, schedule(), {test::circle_arms_plan(), test::single_text_plan(50)},
                     test::constant_texts({1, 2, 0, 0, 3}, 0), features, noise, {});
    ASSERT_EQ(noise.draws(), 101);
    for (const auto& s : noise.shapes) EXPECT_EQ(s, (std::vector<int64_t>{2, 160, kFeatures}));
  }
  {
    test::RecordingNoise noise(false);
    SamplerOptions opt;
    opt.mode = SamplingMode::kSinc;
    sample_timelines(den, schedule(), {test::circle_arms_sinc_plan(), test::single_text_plan(50)},
                     test::constant_texts({1, 2, 3}, 0), features, noise, opt);
    ASSERT_EQ(noise.draws(), 101);
    // One x_t per crop: (bs, max crop length, F).
    for (const auto& s : noise.shapes) EXPECT_EQ(s, (std::vector<int64_t>{3, 160, kFeatures}));
  }
}

TEST(TimelineSampler, SincHardCutsAndLerpRamps) {
  const auto features = test::load_bp_features();
  test::ConstantDenoiser den;
  SamplerOptions opt;
  opt.guidance = 1.0;
  opt.mode = SamplingMode::kSinc;
  GoldenNoise n1(2), n2(2);
  const std::vector<Plan> plans = {test::circle_arms_sinc_plan()};
  const auto texts = test::constant_texts({1, 2}, 0);
  const auto hard = sample_timelines(den, schedule(), plans, texts, features, n1, opt).x0;
  opt.mode = SamplingMode::kSincLerp;
  const auto lerp = sample_timelines(den, schedule(), plans, texts, features, n2, opt).x0;
  const int arm = features[0][0], leg = features[2][0];
  const auto h = hard.accessor<float, 3>();
  const auto l = lerp.accessor<float, 3>();
  for (int t = 0; t < 160; ++t) {
    EXPECT_EQ(h[0][t][arm], t >= 40 && t < 100 ? 2.0f : 1.0f) << t;
    EXPECT_EQ(h[0][t][leg], 1.0f);
    EXPECT_EQ(l[0][t][leg], 1.0f);
    // Windows [35, 45) from 1 to 2 and [95, 105) from 2 to 1, endpoints kept.
    float want = h[0][t][arm];
    if (t >= 35 && t < 45) want = 1.0f + (t - 35) / 9.0f;
    if (t >= 95 && t < 105) want = 2.0f - (t - 95) / 9.0f;
    EXPECT_NEAR(l[0][t][arm], want, 1e-6) << t;
  }
  // A STMC plan (with transition crops) is refused in SINC modes.
  GoldenNoise n3(2);
  EXPECT_THROW(sample_timelines(den, schedule(), {test::circle_arms_plan()},
                                test::constant_texts({1, 2, 0, 0}, 0), features, n3, opt),
               Error);
}

TEST(TimelineSampler, ProgressAndCancellation) {
  const auto features = test::load_bp_features();
  test::ConstantDenoiser den;
  std::vector<std::pair<int, int>> calls;
  std::atomic<bool> cancel{false};
  SamplerOptions opt;
  opt.hooks.progress = [&](int step, int total) {
    calls.push_back({step, total});
    if (step == 3) cancel = true;
  };
  opt.hooks.cancel = &cancel;
  GoldenNoise noise(1);
  try {
    sample_timelines(den, schedule(), {test::single_text_plan(20)}, test::constant_texts({1}, 0),
                     features, noise, opt);
    FAIL() << "not cancelled";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kCancelled);
  }
  EXPECT_EQ(calls, (std::vector<std::pair<int, int>>{{1, 100}, {2, 100}, {3, 100}}));
  EXPECT_EQ(den.calls, 3);  // one batched forward (cond + uncond) per step
  calls.clear();
  cancel = false;
  opt.hooks.progress = [&](int step, int total) { calls.push_back({step, total}); };
  opt.solver = Solver::kDdim;
  opt.ddim_steps = 7;
  GoldenNoise noise2(1);
  sample_timelines(den, schedule(), {test::single_text_plan(20)}, test::constant_texts({1}, 0),
                   features, noise2, opt);
  ASSERT_EQ(calls.size(), 7u);
  EXPECT_EQ(calls.back(), (std::pair<int, int>{7, 7}));
}

TEST(DiffusionLoop, DdimTimestepSpacing) {
  EXPECT_EQ(ddim_timesteps(100, 1), (std::vector<int>{99}));
  EXPECT_EQ(ddim_timesteps(100, 3), (std::vector<int>{32, 66, 99}));
  EXPECT_EQ(ddim_timesteps(100, 10), (std::vector<int>{9, 19, 29, 39, 49, 59, 69, 79, 89, 99}));
  const auto all = ddim_timesteps(100, 100);
  for (int t = 0; t < 100; ++t) EXPECT_EQ(all[t], t);
  EXPECT_THROW(ddim_timesteps(100, 0), Error);
  EXPECT_THROW(ddim_timesteps(100, 101), Error);
}

// DDIM with η = 1 over every step is ancestral DDPM with the textbook σ_t = sqrt(β̃_t); the
// reference σ_t = β̃_t is a different (less noisy) sampler.
TEST(DiffusionLoop, DdimEta1IsTextbookDdpm) {
  const auto features = test::load_bp_features();
  const std::vector<Plan> plans = {test::circle_arms_plan()};
  const auto texts = test::constant_texts({0.7f, -0.3f, 0, 0}, 0.1f);
  const auto run = [&](Solver solver, NoiseScale scale, double eta) {
    test::MixingDenoiser den;
    SamplerOptions opt;
    opt.solver = solver;
    opt.noise_scale = scale;
    opt.ddim_eta = eta;
    GaussianNoise noise(11);
    return sample_timelines(den, schedule(), plans, texts, features, noise, opt).x0;
  };
  const auto ddpm_textbook = run(Solver::kDdpm, NoiseScale::kTextbook, 0);
  const auto ddim_eta1 = run(Solver::kDdim, NoiseScale::kReference, 1.0);
  const auto ddpm_ref = run(Solver::kDdpm, NoiseScale::kReference, 0);
  EXPECT_LT(max_abs_diff(ddpm_textbook, ddim_eta1), 1e-5);
  EXPECT_GT(max_abs_diff(ddpm_textbook, ddpm_ref), 1e-3);
}

// The hybrid sampler (deterministic_from = s): DDIM (η = 0) steps for t >= s, the reference
// DDPM below. s = T is DDPM exactly; s = 1 is DDIM over all T steps; in between, the states
// follow DDIM's down to t = s and leave it after.
TEST(DiffusionLoop, HybridIsDdimThenDdpm) {
  const auto features = test::load_bp_features();
  const std::vector<Plan> plans = {test::circle_arms_plan()};
  const auto texts = test::constant_texts({0.7f, -0.3f, 0, 0}, 0.1f);
  struct Run {
    torch::Tensor x0;
    std::map<int, torch::Tensor> states;  // x_{t-1} after step t
    int draws = 0;
  };
  const auto run = [&](Solver solver, int deterministic_from) {
    test::MixingDenoiser den;
    SamplerOptions opt;
    opt.solver = solver;
    opt.deterministic_from = deterministic_from;
    Run r;
    opt.hooks.on_step = [&r](int t, const torch::Tensor& x) { r.states[t] = x.clone(); };
    GaussianNoise noise(5);
    r.x0 = sample_timelines(den, schedule(), plans, texts, features, noise, opt).x0;
    r.draws = noise.draws();
    return r;
  };
  const int T = schedule().timesteps();
  const Run ddpm = run(Solver::kDdpm, 1 << 30);
  const Run ddim = run(Solver::kDdim, 1 << 30);
  const Run all_det = run(Solver::kDdpm, 1);
  const Run never = run(Solver::kDdpm, T);
  const Run half = run(Solver::kDdpm, 50);
  EXPECT_EQ(max_abs_diff(never.x0, ddpm.x0), 0.0);
  EXPECT_EQ(never.draws, T + 1);
  EXPECT_LT(max_abs_diff(all_det.x0, ddim.x0), 1e-5);
  EXPECT_EQ(half.draws, 1 + 50);  // x_T, then one draw per DDPM step (t = 49..0)
  for (int t : {99, 75, 50}) EXPECT_LT(max_abs_diff(half.states.at(t), ddim.states.at(t)), 1e-5);
  EXPECT_GT(max_abs_diff(half.states.at(49), ddim.states.at(49)), 1e-3);  // fresh noise
  EXPECT_GT(max_abs_diff(half.x0, ddim.x0), 1e-3);
  EXPECT_GT(max_abs_diff(half.x0, ddpm.x0), 1e-3);
}

TEST(TimelineSampler, RejectsInconsistentInputsBeforeWork) {
  const auto features = test::load_bp_features();
  test::ConstantDenoiser den;
  GoldenNoise noise(1);
  Plan bad = test::circle_arms_plan();
  bad.bp_info[0][1].index = 9;
  EXPECT_THROW(sample_timelines(den, schedule(), {bad}, test::constant_texts({1, 2, 0, 0}, 0),
                                features, noise, {}),
               Error);
  bad = test::circle_arms_plan();
  bad.lengths[1] = 71;
  EXPECT_THROW(sample_timelines(den, schedule(), {bad}, test::constant_texts({1, 2, 0, 0}, 0),
                                features, noise, {}),
               Error);
  // Text rows must match the crops.
  EXPECT_THROW(sample_timelines(den, schedule(), {test::circle_arms_plan()},
                                test::constant_texts({1, 2, 0}, 0), features, noise, {}),
               Error);
  auto bad_features = features;
  bad_features[3].push_back(205);
  EXPECT_THROW(sample_timelines(den, schedule(), {test::circle_arms_plan()},
                                test::constant_texts({1, 2, 0, 0}, 0), bad_features, noise, {}),
               Error);
  EXPECT_EQ(den.calls, 0);
  EXPECT_EQ(parse_sampling_mode("sinc_lerp"), SamplingMode::kSincLerp);
  EXPECT_THROW(parse_sampling_mode("diffcollage"), Error);
}

// Own context: a crop reads the places it does not drive from its own state. With a pointwise
// denoiser (each output value depends only on the same input value and the text), the raise
// crop's legs and the walk crop's arms under the raise then never see the other prompt's text;
// with the shared context (the reference) they do.
TEST(TimelineSampler, OwnContextKeepsTheOtherPromptsOutOfAcropsUndrivenParts) {
  const auto features = test::load_bp_features();
  const int legs_f = features[static_cast<int>(BodyPart::kLegs)].front();
  const int arm_f = features[static_cast<int>(BodyPart::kLeftArm)].front();
  struct Pointwise : Denoiser {
    int legs_f = 0, arm_f = 0;
    std::vector<float> raise_legs, walk_arm;  // per call: raise crop frame 20, walk frame 60
    torch::Tensor forward(const DenoiserInput& in) override {
      for (int64_t b = 0; b < in.x.size(0); ++b) {
        const int k = static_cast<int>(in.tx[b][0][1].item<float>());
        if (k == 1 && in.x.size(1) > 20) raise_legs.push_back(in.x[b][20][legs_f].item<float>());
        if (k == 0 && in.x.size(1) > 60) walk_arm.push_back(in.x[b][60][arm_f].item<float>());
      }
      const torch::Tensor text = in.tx.select(1, 0).narrow(1, 0, 1).unsqueeze(1);  // [B, 1, 1]
      return 0.5 * in.x + 0.2 * text;
    }
    int n_features() const override { return kFeatures; }
  };
  auto run = [&](CropContext context, float walk, float raise) {
    Pointwise den;
    den.legs_f = legs_f;
    den.arm_f = arm_f;
    SamplerOptions opt;
    opt.solver = Solver::kDdim;
    opt.ddim_steps = 10;
    opt.context = context;
    test::RecordingNoise noise(false);
    const auto r = sample_timelines(den, schedule(), {test::circle_arms_plan()},
                                    indexed_texts({walk, raise, 0, 0}, 0), features, noise, opt);
    EXPECT_EQ(r.x0.sizes(), (std::vector<int64_t>{1, 160, kFeatures}));
    EXPECT_EQ(noise.draws(), 1);
    return std::make_pair(den.raise_legs, den.walk_arm);
  };
  // Each crop's undriven input under another text of the *other* prompt.
  const auto own = run(CropContext::kOwn, 1.0f, 2.0f);
  const auto own_walk5 = run(CropContext::kOwn, 5.0f, 2.0f);
  const auto own_raise7 = run(CropContext::kOwn, 1.0f, 7.0f);
  ASSERT_EQ(own.first.size(), 20u);  // cond + uncond pass of the raise crop, 10 steps
  EXPECT_EQ(own.first, own_walk5.first) << "the walk's text reached the raise crop's legs";
  EXPECT_EQ(own.second, own_raise7.second) << "the raise's text reached the walk crop's arms";
  EXPECT_NE(own.first, own_raise7.first);  // its own text does reach them
  const auto shared = run(CropContext::kShared, 1.0f, 2.0f);
  EXPECT_NE(shared.first, run(CropContext::kShared, 5.0f, 2.0f).first);
  EXPECT_NE(shared.second, run(CropContext::kShared, 1.0f, 7.0f).second);
  // The own state is a noise draw of its own (the same draw, one larger shape).
  EXPECT_NE(own.first[0], shared.first[0]);
}
