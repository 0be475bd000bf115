#include "sampler/noise_source.h"

#include <torch/torch.h>

#include <cmath>
#include <cstring>
#include <string>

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

}  // namespace stmc::sampler
