#include "sampler/noise_schedule.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "io/safetensors.h"
#include "stmc/error.h"
#include "test_support.h"

using stmc::sampler::NoiseSchedule;

TEST(NoiseSchedule, MatchesGoldenConstantsToRelative1e12) {
  const auto st = stmc::io::SafeTensors::load(stmc::test::golden_path("schedule.safetensors"));
  const NoiseSchedule s = NoiseSchedule::cosine(100, 0.008);
  const std::pair<const char*, const std::vector<double>*> arrays[] = {
      {"betas", &s.betas()},
      {"alphas", &s.alphas()},
      {"alphas_cumprod", &s.alphas_cumprod()},
      {"alphas_cumprod_prev", &s.alphas_cumprod_prev()},
      {"sqrt_alphas_cumprod", &s.sqrt_alphas_cumprod()},
      {"sqrt_one_minus_alphas_cumprod", &s.sqrt_one_minus_alphas_cumprod()},
      {"posterior_variance", &s.posterior_variance()},
      {"posterior_mean_coef1", &s.posterior_mean_coef1()},
      {"posterior_mean_coef2", &s.posterior_mean_coef2()},
  };
  int checked = 0;
  for (const auto& [name, ours] : arrays) {
    ASSERT_TRUE(st.has(name)) << name;
    const std::vector<double> ref = st.get(name).to_f64();
    ASSERT_EQ(ref.size(), ours->size()) << name;
    double worst = 0;
    for (size_t t = 0; t < ref.size(); ++t) {
      const double rel = ref[t] == 0 ? std::abs((*ours)[t]) : std::abs((*ours)[t] / ref[t] - 1);
      worst = std::max(worst, rel);
      EXPECT_LE(rel, 1e-12) << name << "[" << t << "] ours " << (*ours)[t] << " ref " << ref[t];
    }
    std::printf("[ golden  ] schedule %-30s max rel err %.2e\n", name, worst);
    ++checked;
  }
  // Every golden array is one we compute.
  EXPECT_EQ(checked, static_cast<int>(st.names().size()));
}

TEST(NoiseSchedule, ShapeOfTheCurveAndOtherLengths) {
  const NoiseSchedule s = NoiseSchedule::cosine(100);
  EXPECT_EQ(s.betas().back(), 0.999);  // clipped
  EXPECT_EQ(s.posterior_variance()[0], 0.0);
  EXPECT_EQ(s.posterior_mean_coef1()[0], 1.0);
  EXPECT_EQ(s.posterior_mean_coef2()[0], 0.0);
  for (int t = 1; t < 100; ++t) EXPECT_LT(s.alphas_cumprod()[t], s.alphas_cumprod()[t - 1]);
  const NoiseSchedule s1000 = NoiseSchedule::cosine(1000);
  EXPECT_EQ(s1000.timesteps(), 1000);
  EXPECT_NEAR(s1000.alphas_cumprod()[499], s.alphas_cumprod()[49], 2e-3);  // same curve
  EXPECT_THROW(NoiseSchedule::cosine(0), stmc::Error);
}
