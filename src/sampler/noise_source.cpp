#include "sampler/noise_source.h"

#include <cmath>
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
  // A per-draw base far apart from other draws' counters: hashing (seed, k) makes the streams of
  // draws unrelated even though each one is a run of consecutive splitmix64 counters.
  const uint64_t base =
      splitmix64(splitmix64(seed_) ^ (static_cast<uint64_t>(k_) * 0xD1B54A32D192ED03ull));
  const double kTwoPi = 6.283185307179586476925;
  const double kInv53 = 1.0 / 9007199254740992.0;  // 2^-53
  for (int64_t i = 0; 2 * i < n; ++i) {
    const uint64_t a = splitmix64(base + 2 * static_cast<uint64_t>(i));
    const uint64_t b = splitmix64(base + 2 * static_cast<uint64_t>(i) + 1);
    // u1 in (0, 1] so log(u1) is finite; u2 in [0, 1).
    const double u1 = (static_cast<double>(a >> 11) + 1.0) * kInv53;
    const double u2 = static_cast<double>(b >> 11) * kInv53;
    const double r = std::sqrt(-2.0 * std::log(u1));
    out[2 * i] = static_cast<float>(r * std::cos(kTwoPi * u2));
    if (2 * i + 1 < n) out[2 * i + 1] = static_cast<float>(r * std::sin(kTwoPi * u2));
  }
  ++k_;
}

std::unique_ptr<NoiseSource> make_noise_source(NoiseKind kind, uint64_t seed) {
  if (kind == NoiseKind::kGolden) return std::make_unique<GoldenNoise>(seed);
  return std::make_unique<GaussianNoise>(seed);
}

}  // namespace stmc::sampler
