#include "sampler/noise_source.h"

#include <torch/torch.h>

#include <cmath>
#include <cstring>
#include <string>
#include <utility>

#include "stmc/error.h"

namespace stmc::sampler {
namespace {

int64_t checked_numel(const std::vector<int64_t>& shape) {
  int64_t n = 1;
  for (int64_t d : shape) {
    if (d < 0) throw_internal("noise draw with a negative dimension");
    n *= d;
  }
  return n;
}

}  // namespace

void GoldenNoise::next(const std::vector<int64_t>& shape, float* out) {
  const int64_t n = checked_numel(shape);
  // key_c = S·2^48 + k·2^36 + e·16 + c, all wrapping in uint64.
  const uint64_t base = (seed_ << 48) + (static_cast<uint64_t>(k_) << 36);
  for (int64_t e = 0; e < n; ++e) {
    const uint64_t key = base + (static_cast<uint64_t>(e) << 4);
    int64_t sum = 0;
    for (uint64_t c = 0; c < 12; ++c) sum += static_cast<int64_t>(splitmix64(key + c) >> 40);
    // (Σu − 6·2^24)/2^24 is exact in double; one rounding to float32.
    const double z = static_cast<double>(sum - 6 * (int64_t{1} << 24)) / 16777216.0;
    out[e] = static_cast<float>(z);
  }
  ++k_;
}

void GaussianNoise::next(const std::vector<int64_t>& shape, float* out) {
  const int64_t n = checked_numel(shape);
  const int64_t pairs = (n + 1) / 2;
  // A per-draw base far apart from other draws' counters: hashing (seed, k) makes the streams of
  // draws unrelated even though each one is a run of consecutive splitmix64 counters.
  const uint64_t base =
      splitmix64(splitmix64(seed_) ^ (static_cast<uint64_t>(k_) * 0xD1B54A32D192ED03ull));
  // Uniforms from the counters (serial, cheap), the transcendental part vectorized by torch.
  torch::Tensor u = torch::empty({2, pairs}, torch::kFloat32);
  float* u1 = u.data_ptr<float>();
  float* u2 = u1 + pairs;
  constexpr float kInv32 = 1.0f / 4294967296.0f;  // 2^-32
  for (int64_t i = 0; i < pairs; ++i) {
    const uint64_t a = splitmix64(base + 2 * static_cast<uint64_t>(i));
    const uint64_t b = splitmix64(base + 2 * static_cast<uint64_t>(i) + 1);
    // u1 in (0, 1] so log(u1) is finite (|z| up to 6.7); u2 in [0, 1).
    u1[i] = static_cast<float>((a >> 32) + 1) * kInv32;
    u2[i] = static_cast<float>(b >> 40) * (1.0f / 16777216.0f);
  }
  const torch::Tensor r = u[0].log_().mul_(-2.0f).sqrt_();                            // [pairs]
  const torch::Tensor theta = u[1].mul_(6.283185307179586f);                          // [pairs]
  torch::Tensor z = torch::stack({r * torch::cos(theta), r * torch::sin(theta)}, 1);  // [pairs, 2]
  std::memcpy(out, z.data_ptr<float>(), static_cast<size_t>(n) * sizeof(float));
  ++k_;
}

std::unique_ptr<NoiseSource> make_noise_source(NoiseKind kind, uint64_t seed) {
  if (kind == NoiseKind::kGolden) return std::make_unique<GoldenNoise>(seed);
  return std::make_unique<GaussianNoise>(seed);
}

BatchNoise::BatchNoise(std::vector<std::unique_ptr<NoiseSource>> timelines)
    : sources_(std::move(timelines)) {
  if (sources_.empty()) throw_internal("BatchNoise without timelines");
}

void BatchNoise::set_layout(const std::vector<int64_t>& shape,
                            std::vector<TimelineNoiseLayout> layout) {
  if (layout.size() != sources_.size())
    throw_internal("BatchNoise: a layout of " + std::to_string(layout.size()) + " timelines for " +
                   std::to_string(sources_.size()) + " streams");
  const int64_t n = checked_numel(shape);
  for (const TimelineNoiseLayout& l : layout)
    for (const TimelineNoiseLayout::Run& r : l.runs)
      if (r.length < 0 || r.alone < 0 || r.batch < 0 || r.alone + r.length > l.alone_numel ||
          r.batch + r.length > n)
        throw_internal("BatchNoise: a layout run outside its draw");
  for (auto& [s, l] : layouts_)
    if (s == shape) {
      l = std::move(layout);
      return;
    }
  layouts_.emplace_back(shape, std::move(layout));
}

void BatchNoise::next(const std::vector<int64_t>& shape, float* out) {
  const std::vector<TimelineNoiseLayout>* layout = nullptr;
  for (const auto& [s, l] : layouts_)
    if (s == shape) layout = &l;
  if (layout == nullptr) throw_internal("BatchNoise: a draw of a shape without a layout");
  std::memset(out, 0, static_cast<size_t>(checked_numel(shape)) * sizeof(float));
  for (size_t i = 0; i < sources_.size(); ++i) {
    const TimelineNoiseLayout& l = (*layout)[i];
    alone_.resize(static_cast<size_t>(l.alone_numel));
    sources_[i]->next({l.alone_numel}, alone_.data());
    for (const TimelineNoiseLayout::Run& r : l.runs)
      std::memcpy(out + r.batch, alone_.data() + r.alone,
                  static_cast<size_t>(r.length) * sizeof(float));
  }
  ++k_;
}

std::unique_ptr<BatchNoise> make_batch_noise(NoiseKind kind, const std::vector<uint64_t>& seeds) {
  std::vector<std::unique_ptr<NoiseSource>> sources;
  for (const uint64_t s : seeds) sources.push_back(make_noise_source(kind, s));
  return std::make_unique<BatchNoise>(std::move(sources));
}

}  // namespace stmc::sampler
