// Shared fixtures of the sampler tests: the body-part feature table (the motion module's), hand-
// built plans and fake denoisers with known outputs.
#pragma once

#include <torch/torch.h>

#include <functional>
#include <string>
#include <vector>

#include <algorithm>
#include "sampler/crop_layout.h"
#include "sampler/denoiser.h"
#include "sampler/guided_denoiser.h"
#include "sampler/noise_source.h"
#include "stmc/plan.h"

namespace stmc::test {

inline constexpr int kFeatures = 205;

sampler::BodyPartFeatures load_bp_features();

// The worked example of spec §2 (walking_circle_raising_arms, l = 10): texts walk [0,160) legs,
// raise [35,105) arms, transitions [35,45) and [95,105) on both arms. Hand-written from the spec.
Plan circle_arms_plan();
// One text over [0, n) with every body part, no transitions.
Plan single_text_plan(int n);
// circle_arms_plan() as SINC builds it (extend = false, uncond = false): walk [0,160),
// raise [40,100), no transition crops; lerp windows [35,45) and [95,105) on the arms.
Plan circle_arms_sinc_plan();

// Per-crop text tokens [N, 1, D] with value cond_values[k] everywhere (mask true), uncond tokens
// with value uncond_value.
sampler::CropTexts constant_texts(const std::vector<float>& cond_values, float uncond_value,
                                  int dim = 8);

// x0 = tx[b, 0, 0] at every frame and feature: a constant per crop and pass.
class ConstantDenoiser : public sampler::Denoiser {
 public:
  torch::Tensor forward(const sampler::DenoiserInput& in) override;
  int n_features() const override { return kFeatures; }
  int calls = 0;
  long long rows = 0;
};

// A denoiser whose output mixes the frame, the masked mean over the crop's valid frames, the text
// and t: any mistake in masking, row order or grouping changes it.
class MixingDenoiser : public sampler::Denoiser {
 public:
  torch::Tensor forward(const sampler::DenoiserInput& in) override;
  // Its ops are differentiable as they are.
  torch::Tensor forward_differentiable(const sampler::DenoiserInput& in) override {
    ++grad_calls;
    return forward(in);
  }
  int grad_calls = 0;
  int n_features() const override { return kFeatures; }
  int calls = 0;
};

// Records the shapes of the draws and returns zeros after draw 0 (which comes from `inner`).
class RecordingNoise : public sampler::NoiseSource {
 public:
  explicit RecordingNoise(bool zero_after_first) : zero_(zero_after_first), inner_(7) {}
  void next(const std::vector<int64_t>& shape, float* out) override;
  int64_t draws() const override { return static_cast<int64_t>(shapes.size()); }
  std::vector<std::vector<int64_t>> shapes;

 private:
  bool zero_;
  sampler::GaussianNoise inner_;
};

// ---- definitions (header-only: tests/torch has no helper sources in CMake) ----

inline constexpr BodyPartSet kArms = 0x3;  // left arm, right arm

inline CropInfo info(int index, int os, int oe, int cs, int ce) {
  return {index, {os, oe}, {cs, ce}};
}

inline sampler::BodyPartFeatures load_bp_features() {
  return sampler::smplrifke_body_part_features();
}

inline Plan circle_arms_plan() {
  Plan p;
  p.overlap_frames = 10;
  p.overlap_left = 5;
  p.overlap_right = 5;
  p.max_t = 160;
  p.original = {{"walking in a circle", 0, 160, body_part_bit(BodyPart::kLegs)},
                {"raising both arms in the air", 40, 100, kArms}};
  p.extended = {{0, 160}, {35, 105}};
  p.all_intervals = {{0, 160}, {35, 105}, {35, 45}, {95, 105}};
  p.trans_intervals = {{35, 45}, {95, 105}};
  p.texts = {"walking in a circle", "raising both arms in the air", "", ""};
  p.lengths = {160, 70, 10, 10};
  p.n_uncond = 2;
  for (int bp = 0; bp < kNumBodyParts; ++bp) {
    if ((kArms >> bp) & 1) {
      p.bp_info[bp] = {info(0, 0, 45, 0, 45), info(1, 35, 105, 0, 70), info(0, 95, 160, 95, 160)};
      p.bp_trans_info[bp] = {info(2, 35, 45, 0, 10), info(3, 95, 105, 0, 10)};
      p.bp_trans_info_lerp[bp] = p.bp_trans_info[bp];
    } else {
      p.bp_info[bp] = {info(0, 0, 160, 0, 160)};
    }
  }
  return p;
}

inline Plan single_text_plan(int n) {
  Plan p;
  p.max_t = n;
  p.original = {{"t", 0, n, kAllBodyParts}};
  p.extended = {{0, n}};
  p.all_intervals = {{0, n}};
  p.texts = {"t"};
  p.lengths = {n};
  for (int bp = 0; bp < kNumBodyParts; ++bp) p.bp_info[bp] = {info(0, 0, n, 0, n)};
  return p;
}

inline Plan circle_arms_sinc_plan() {
  Plan p = circle_arms_plan();
  p.extend = false;
  p.uncond = false;
  p.extended = {{0, 160}, {40, 100}};
  p.all_intervals = {{0, 160}, {40, 100}};
  p.trans_intervals = {{35, 45}, {95, 105}};
  p.texts = {"walking in a circle", "raising both arms in the air"};
  p.lengths = {160, 60};
  p.n_uncond = 0;
  for (int bp = 0; bp < kNumBodyParts; ++bp) {
    p.bp_trans_info[bp].clear();
    if ((kArms >> bp) & 1) {
      p.bp_info[bp] = {info(0, 0, 40, 0, 40), info(1, 40, 100, 0, 60), info(0, 100, 160, 100, 160)};
    }
  }
  return p;
}

inline sampler::CropTexts constant_texts(const std::vector<float>& cond_values, float uncond_value,
                                         int dim) {
  const int64_t n = static_cast<int64_t>(cond_values.size());
  sampler::CropTexts t;
  t.tx = torch::tensor(cond_values, torch::kFloat32).view({n, 1, 1}).expand({n, 1, dim}).clone();
  t.tx_mask = torch::ones({n, 1}, torch::kBool);
  t.tx_uncond = torch::full({n, 1, dim}, uncond_value, torch::kFloat32);
  t.tx_uncond_mask = torch::ones({n, 1}, torch::kBool);
  return t;
}

inline torch::Tensor ConstantDenoiser::forward(const sampler::DenoiserInput& in) {
  ++calls;
  rows += in.x.size(0);
  torch::Tensor v = in.tx.select(1, 0).select(1, 0);  // [B]
  return v.view({-1, 1, 1}).expand_as(in.x).clone();  // [B, L, F]
}

inline torch::Tensor MixingDenoiser::forward(const sampler::DenoiserInput& in) {
  ++calls;
  const torch::Tensor m = in.mask.to(torch::kFloat32).unsqueeze(2);                  // [B, L, 1]
  const torch::Tensor mean = (in.x * m).sum(1, true) / m.sum(1, true).clamp_min(1);  // [B, 1, F]
  const torch::Tensor text = in.tx.select(1, 0).narrow(1, 0, 1).unsqueeze(1);        // [B, 1, 1]
  const torch::Tensor t = in.t.to(torch::kFloat32).view({-1, 1, 1});                 // [B, 1, 1]
  const torch::Tensor pos = torch::arange(in.x.size(1), torch::kFloat32).view({1, -1, 1});
  // Garbage on padded frames: the sampler must not read them.
  const torch::Tensor pad = (1 - m) * 1e3;
  return 0.6 * in.x + 0.3 * mean + 0.2 * text + 0.01 * t + 0.001 * pos + pad;  // [B, L, F]
}

inline void RecordingNoise::next(const std::vector<int64_t>& shape, float* out) {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  if (shapes.empty() || !zero_) {
    inner_.next(shape, out);
  } else {
    std::fill(out, out + n, 0.0f);
  }
  shapes.push_back(shape);
}

}  // namespace stmc::test
