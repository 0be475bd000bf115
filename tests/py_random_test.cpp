// PyRandom against CPython's random module. Expected values come from the MT19937 reference
// (mt19937ar.c, init_genrand(5489)) and from running python3 3.11:
//   python3 -c "import random; random.seed(1234); print(random.getrandbits(32))"
#include "core/py_random.h"

#include <gtest/gtest.h>

#include <vector>

namespace stmc::core {
namespace {

TEST(PyRandom, Mt19937ReferenceOutputs) {
  PyRandom r;
  r.seed_genrand(5489u);
  EXPECT_EQ(r.next_u32(), 3499211612u);
  EXPECT_EQ(r.next_u32(), 581869302u);
  EXPECT_EQ(r.next_u32(), 3890346734u);
  EXPECT_EQ(r.next_u32(), 3586334585u);
  // The 10000th output of the default-seeded generator (C++ [rand.predef] mt19937 check value).
  PyRandom d;
  d.seed_genrand(5489u);
  uint32_t v = 0;
  for (int i = 0; i < 10000; ++i) v = d.next_u32();
  EXPECT_EQ(v, 4123659995u);
}

TEST(PyRandom, SeedIntLikePython) {
  PyRandom r(1234);
  const std::vector<uint32_t> want = {4150886329u, 3342196574u, 1892932127u, 501869158u, 32175636u};
  for (uint32_t w : want) EXPECT_EQ(r.getrandbits(32), w);

  PyRandom zero(0);
  EXPECT_EQ(zero.getrandbits(32), 3626764237u);
  EXPECT_EQ(zero.getrandbits(32), 1654615998u);
  PyRandom neg(-7);  // random.seed uses abs()
  EXPECT_EQ(neg.getrandbits(32), 1390851128u);
  PyRandom big((int64_t{1} << 40) + 5);  // two key words
  EXPECT_EQ(big.getrandbits(32), 2166296868u);
  EXPECT_EQ(big.getrandbits(32), 2220160828u);
  PyRandom max;
  max.seed_by_array({0xffffffffu, 0xffffffffu});  // random.seed(2**64 - 1)
  EXPECT_EQ(max.getrandbits(32), 93740670u);
}

TEST(PyRandom, GetrandbitsWidths) {
  PyRandom r(1234);
  EXPECT_EQ(r.getrandbits(1), 1u);
  EXPECT_EQ(r.getrandbits(2), 3u);
  EXPECT_EQ(r.getrandbits(7), 56u);
  EXPECT_EQ(r.getrandbits(31), 250934579u);
  EXPECT_EQ(r.getrandbits(33), 32175636u);
  EXPECT_EQ(r.getrandbits(64), 17386697504169769072ull);
}

TEST(PyRandom, RandbelowShuffleRandom) {
  PyRandom r(1234);
  const std::vector<uint64_t> n = {2, 3, 5, 100, uint64_t{1} << 31, 1};
  const std::vector<uint64_t> want = {1, 0, 0, 11, 150006740, 0};
  for (size_t i = 0; i < n.size(); ++i) EXPECT_EQ(r.randbelow(n[i]), want[i]) << "n=" << n[i];

  PyRandom s(1234);
  std::vector<int> v = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
  s.shuffle(v);
  EXPECT_EQ(v, (std::vector<int>{2, 8, 3, 5, 6, 4, 9, 0, 1, 7}));

  // Lists shorter than 2 consume nothing; the stream continues across calls.
  PyRandom c(1234);
  std::vector<int> empty;
  std::vector<int> one = {4};
  c.shuffle(empty);
  c.shuffle(one);
  std::vector<int> a = {0, 1};
  std::vector<int> b = {5, 6, 7};
  c.shuffle(a);
  c.shuffle(b);
  EXPECT_EQ(a, (std::vector<int>{0, 1}));
  EXPECT_EQ(b, (std::vector<int>{6, 7, 5}));
  EXPECT_EQ(c.getrandbits(32), 389311301u);

  PyRandom f(1234);
  EXPECT_DOUBLE_EQ(f.random(), 0.9664535356921388);
}

}  // namespace
}  // namespace stmc::core
