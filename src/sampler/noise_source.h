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

// Where one timeline's draw alone lands in a batch's draw: runs of floats copied from the
// timeline's own draw (`alone_numel` floats, flat) to the batch's. Places of the batch that no
// run covers (padding beyond a timeline's frames or crops) are 0.
struct TimelineNoiseLayout {
  struct Run {
    int64_t alone = 0, batch = 0, length = 0;
  };
  int64_t alone_numel = 0;
  std::vector<Run> runs;
};

// A batch of timelines whose noise comes from a stream per timeline (GenerateOptions::seeds).
// Both sources above make element e of a draw a function of (seed, k, e) alone, so a timeline
// whose draw alone is put in its places of the batch's draw gets, at every step, the noise it
// gets when it is sampled alone, whatever else shares the batch. The sampler, which knows the
// state's layout, sets a layout per draw shape (set_layout) before its first draw.
class BatchNoise final : public NoiseSource {
 public:
  explicit BatchNoise(std::vector<std::unique_ptr<NoiseSource>> timelines);
  int timelines() const { return static_cast<int>(sources_.size()); }
  void set_layout(const std::vector<int64_t>& shape, std::vector<TimelineNoiseLayout> layout);
  void next(const std::vector<int64_t>& shape, float* out) override;
  int64_t draws() const override { return k_; }

 private:
  std::vector<std::unique_ptr<NoiseSource>> sources_;
  std::vector<std::pair<std::vector<int64_t>, std::vector<TimelineNoiseLayout>>> layouts_;
  std::vector<float> alone_;
  int64_t k_ = 0;
};
std::unique_ptr<BatchNoise> make_batch_noise(NoiseKind kind, const std::vector<uint64_t>& seeds);

// The splitmix64 finaliser (Steele, Lea & Flood 2014) as in golden README §5: x + golden gamma,
// then the two xor-shift-multiply rounds.
inline uint64_t splitmix64(uint64_t x) {
  uint64_t z = x + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace stmc::sampler
