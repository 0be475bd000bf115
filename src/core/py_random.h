// PyRandom: a bit-exact port of CPython's `random.Random` core (Modules/_randommodule.c and
// Lib/random.py): MT19937, `seed(int)`, `getrandbits`, `_randbelow`, `shuffle`, `random()`.
// The reference breaks SINC-heuristic ties with `random.shuffle` on the global stream seeded by
// `pl.seed_everything(1234)` (spec §2 "Randomness"); reproducing its stream reproduces its plans.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace stmc::core {

class PyRandom {
 public:
  // `random.seed(seed)`: init_by_array over the 32-bit words of |seed|, least significant first.
  explicit PyRandom(int64_t seed = 1234) { seed_int(seed); }

  void seed_int(int64_t seed);
  // The MT19937 reference seeding (init_genrand), as used by the MT paper's test vectors.
  void seed_genrand(uint32_t s);
  // CPython's init_by_array (the key words, least significant first).
  void seed_by_array(const std::vector<uint32_t>& key);

  // One raw 32-bit MT19937 output (genrand_uint32).
  uint32_t next_u32();
  // `random.getrandbits(k)` for 0 <= k <= 64: 32-bit words, least significant first; the last
  // (partial) word takes the top bits of a draw.
  uint64_t getrandbits(int k);
  // `random._randbelow(n)` (n >= 1): rejection sampling with k = n.bit_length() bits.
  uint64_t randbelow(uint64_t n);
  // `random.random()`: 53-bit double in [0, 1).
  double random();

  // `random.shuffle(x)`: Fisher-Yates from the end, j = _randbelow(i + 1). Consumes nothing for
  // fewer than two elements.
  template <typename T>
  void shuffle(std::vector<T>& x) {
    for (size_t i = x.size(); i-- > 1;) {
      const size_t j = static_cast<size_t>(randbelow(i + 1));
      std::swap(x[i], x[j]);
    }
  }

 private:
  static constexpr int kN = 624;
  std::array<uint32_t, kN> mt_{};
  int mti_ = kN + 1;
};

}  // namespace stmc::core
