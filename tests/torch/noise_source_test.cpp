#include "sampler/noise_source.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <regex>

#include "io/safetensors.h"
#include "test_support.h"

using stmc::sampler::GaussianNoise;
using stmc::sampler::GoldenNoise;

TEST(GoldenNoise, BitExactOnEveryNoiseCheckTensor) {
  const auto st = stmc::io::SafeTensors::load(stmc::test::golden_path("noise_check.safetensors"));
  const std::regex name_re("seed([0-9]+)_draw([0-9]+)_.*");
  int checked = 0;
  for (const std::string& name : st.names()) {
    std::smatch m;
    ASSERT_TRUE(std::regex_match(name, m, name_re)) << "unexpected tensor name " << name;
    const uint64_t seed = std::stoull(m[1]);
    const int draw = std::stoi(m[2]);
    const auto& ref = st.get(name);
    GoldenNoise noise(seed);
    std::vector<float> skip;
    for (int k = 0; k < draw; ++k) noise.next({0}, skip.data());  // draws before k: any shape
    std::vector<float> ours(static_cast<size_t>(ref.numel()));
    noise.next(ref.shape, ours.data());
    const std::vector<float> want = ref.to_f32();
    size_t mismatches = 0;
    for (size_t e = 0; e < want.size(); ++e) mismatches += ours[e] != want[e];
    EXPECT_EQ(mismatches, 0u) << name;
    std::printf("[ golden  ] noise %-28s %zu values, %zu mismatches\n", name.c_str(), want.size(),
                mismatches);
    ++checked;
  }
  EXPECT_GT(checked, 0) << "noise_check.safetensors holds no seedS_drawK_* tensor";
  std::printf("[ golden  ] %d noise_check tensors\n", checked);
}

namespace {

struct Moments {
  double mean = 0, var = 0, kurt = 0, gt3 = 0, gt4 = 0, maxabs = 0;
};

Moments moments(const std::vector<float>& v) {
  Moments m;
  const double n = static_cast<double>(v.size());
  for (float x : v) m.mean += x;
  m.mean /= n;
  double m4 = 0;
  for (float x : v) {
    const double d = x - m.mean;
    m.var += d * d;
    m4 += d * d * d * d;
    m.gt3 += std::abs(x) > 3;
    m.gt4 += std::abs(x) > 4;
    m.maxabs = std::max(m.maxabs, std::abs(static_cast<double>(x)));
  }
  m.var /= n;
  m.kurt = m4 / n / (m.var * m.var);
  m.gt3 /= n;
  m.gt4 /= n;
  return m;
}

}  // namespace

TEST(GaussianNoise, MomentsAndTailsOfAStandardNormal) {
  GaussianNoise noise(42);
  const int64_t n = 1 << 21;  // 2M draws: standard error of the mean 7e-4
  std::vector<float> v(n);
  noise.next({n}, v.data());
  const Moments m = moments(v);
  std::printf("[ stats   ] mean %.2e var %.5f kurtosis %.4f P(|z|>3) %.5f P(|z|>4) %.2e max %.2f\n",
              m.mean, m.var, m.kurt, m.gt3, m.gt4, m.maxabs);
  EXPECT_NEAR(m.mean, 0.0, 5 * 7e-4);
  EXPECT_NEAR(m.var, 1.0, 5e-3);
  EXPECT_NEAR(m.kurt, 3.0, 0.03);
  EXPECT_NEAR(m.gt3, 0.0026998, 0.0002);  // 2·(1 − Φ(3))
  EXPECT_NEAR(m.gt4, 6.334e-5, 2.5e-5);   // 2·(1 − Φ(4)): ~133 expected
  EXPECT_GT(m.maxabs, 4.5);               // real tails, unlike the |z| <= 6 Irwin–Hall
  // Neighbouring elements (the Box–Muller pair and across pairs) are uncorrelated.
  for (int lag : {1, 2, 205}) {
    double c = 0;
    for (int64_t i = 0; i + lag < n; ++i) c += static_cast<double>(v[i]) * v[i + lag];
    EXPECT_NEAR(c / (n - lag), 0.0, 5e-3) << "lag " << lag;
  }
}

TEST(GaussianNoise, ReproducibleAndIndependentOfShapeAndChunking) {
  GaussianNoise a(7), b(7), c(8);
  std::vector<float> a0(1001), a1(1001), b0(1001), b1(1001), c0(1001);
  a.next({1001}, a0.data());
  a.next({7, 11, 13}, a1.data());
  b.next({1001}, b0.data());
  b.next({1001}, b1.data());
  c.next({1001}, c0.data());
  EXPECT_EQ(a0, b0);
  EXPECT_EQ(a1, b1);  // values depend on (seed, draw, index) only
  EXPECT_NE(a0, a1);
  EXPECT_NE(a0, c0);
  EXPECT_EQ(a.draws(), 2);
  // A prefix of a longer draw equals a shorter draw (odd length: the last pair is cut).
  GaussianNoise d(7);
  std::vector<float> d0(10);
  d.next({10}, d0.data());
  EXPECT_TRUE(std::equal(d0.begin(), d0.end(), a0.begin()));
}
