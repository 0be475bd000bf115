// Where the sampler's Gaussian noise comes from. A sampler asks for its draws in a fixed order
// (draw 0 = x_T, then one per step: spec §12, golden README §5), so a seeded source makes a run
// reproducible. Torch-free on purpose: the sampler wraps the floats into tensors.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

namespace stmc::sampler {

class NoiseSource {
 public:
  virtual ~NoiseSource() = default;
  // Fills `out` (row-major, numel = product of `shape`) with the next draw, N(0, 1) per element.
  // Draws are numbered 0, 1, 2, ... in call order.
  virtual void next(const std::vector<int64_t>& shape, float* out) = 0;
  // Number of draws made so far.
  virtual int64_t draws() const = 0;
};

// The golden generator of the conformance files (golden README §5), bit-exact: element e of draw
// k with seed S is an Irwin–Hall sum of 12 uniform 24-bit integers from
// splitmix64(S·2^48 + k·2^36 + e·16 + c), c = 0..11 (uint64, wrapping). Mean 0, variance 1,
// |z| <= 6: not Gaussian in the tails, so it is for conformance, not the default.
class GoldenNoise final : public NoiseSource {
 public:
  explicit GoldenNoise(uint64_t seed) : seed_(seed) {}
  void next(const std::vector<int64_t>& shape, float* out) override;
  int64_t draws() const override { return k_; }

 private:
  uint64_t seed_;
  int64_t k_ = 0;
};

// The default: true N(0, 1) by Box–Muller from a counter-based stream. Each element pair (2i,
// 2i+1) of draw k takes two 64-bit words of splitmix64 at counter (base_k + 2i, base_k + 2i + 1),
// base_k a hash of (seed, k): u1 from the high 32 bits, u2 from the high 24, in float32. The
// value of an element depends only on (seed, k, index), so the result cannot depend on thread
// counts or chunking. The log/sqrt/cos/sin run as vectorized torch ops.
class GaussianNoise final : public NoiseSource {
 public:
  explicit GaussianNoise(uint64_t seed) : seed_(seed) {}
  void next(const std::vector<int64_t>& shape, float* out) override;
  int64_t draws() const override { return k_; }

 private:
  uint64_t seed_;
  int64_t k_ = 0;
};

enum class NoiseKind { kGaussian, kGolden };
std::unique_ptr<NoiseSource> make_noise_source(NoiseKind kind, uint64_t seed);

// The splitmix64 finaliser (Steele, Lea & Flood 2014) as in golden README §5: x + golden gamma,
// then the two xor-shift-multiply rounds.
inline uint64_t splitmix64(uint64_t x) {
  uint64_t z = x + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace stmc::sampler
