#include "motion/feature_normalizer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <random>

#include "core/file_util.h"
#include "io/safetensors.h"
#include "stmc/error.h"
#include "test_support.h"

using namespace stmc;
using motion::FeatureNormalizer;

namespace {
nlohmann::json load_index(const std::string& name) {
  return nlohmann::json::parse(core::read_file(test::golden_path(name)));
}
FeatureNormalizer normalizer_of(const io::SafeTensors& st, const std::string& prefix) {
  return FeatureNormalizer(st.get(prefix + ".mean").to_f64(), st.get(prefix + ".std").to_f64());
}
}  // namespace

TEST(FeatureNormalizer, StatisticsAndInverse) {
  std::mt19937 rng(4);
  std::normal_distribution<double> g(0.0, 1.0);
  const int dim = 5, n = 400;
  std::vector<double> rows(dim * n);
  for (int r = 0; r < n; ++r)
    for (int i = 0; i < dim; ++i) rows[r * dim + i] = 3.0 * i - 1.0 + (0.5 + i) * g(rng);
  auto norm = FeatureNormalizer::from_data(rows, dim);
  ASSERT_EQ(norm.dim(), dim);
  // Unbiased std, as torch.std: the normalized data has mean 0 and sample variance 1.
  const auto z = norm.normalized(rows);
  for (int i = 0; i < dim; ++i) {
    double m = 0, v = 0;
    for (int r = 0; r < n; ++r) m += z[r * dim + i] / n;
    for (int r = 0; r < n; ++r) v += (z[r * dim + i] - m) * (z[r * dim + i] - m) / (n - 1);
    EXPECT_NEAR(m, 0.0, 1e-12);
    EXPECT_NEAR(v, 1.0, 1e-10);  // s^2 / (s + 1e-12)^2 = 1 - 2e-12 / s
  }
  const auto back = norm.unnormalized(z);
  for (size_t i = 0; i < rows.size(); ++i) EXPECT_NEAR(back[i], rows[i], 1e-12);
  // A constant feature (std 0) stays finite thanks to the 1e-12.
  const FeatureNormalizer flat({1.0}, {0.0});
  EXPECT_EQ(flat.normalized(std::vector<double>{1.0})[0], 0.0);
  EXPECT_TRUE(std::isfinite(flat.normalized(std::vector<double>{1.5})[0]));
}

TEST(FeatureNormalizer, RejectsBadInput) {
  EXPECT_THROW(FeatureNormalizer({1.0, 2.0}, {1.0}), Error);
  EXPECT_THROW(FeatureNormalizer({}, {}), Error);
  EXPECT_THROW(FeatureNormalizer({1.0}, {-1.0}), Error);
  EXPECT_THROW(FeatureNormalizer({NAN}, {1.0}), Error);
  EXPECT_THROW(FeatureNormalizer::from_data(std::vector<double>(3), 3), Error);  // one row
  EXPECT_THROW(FeatureNormalizer::from_data(std::vector<double>(7), 3), Error);
  const FeatureNormalizer n({0.0, 0.0}, {1.0, 1.0});
  EXPECT_THROW(n.normalized(std::vector<double>(3)), Error);
}

// float32 paths against the reference's float32 tensors: the sampler's x0_unnorm
// (= x0_norm * (std + 1e-12) + mean, golden README §5) and the denoiser's normalized text
// input tx (= (tx_raw - mean) / (std + 1e-12) on valid tokens, README §4).
// The golden README's tolerances: x0_unnorm 1e-3 (§5 table), the denoiser's inputs and debug
// tensors 1e-4 (§4).
constexpr double kUnnormTol = 1e-3;
constexpr double kTextTol = 1e-4;

TEST(FeatureNormalizer, MatchesReferenceFloat32) {
  const auto samp = load_index("sampling_cases.json");
  int n_samp = 0;
  double err_unnorm = 0;
  for (const auto& c : samp["cases"]) {
    if (!c.value("has_x0_unnorm", false)) continue;
    const auto den =
        io::SafeTensors::load(test::golden_path(c["denoiser"].get<std::string>() + ".safetensors"));
    const auto norm = normalizer_of(den, "motion_normalizer");
    const auto st = io::SafeTensors::load(test::golden_path(c["file"].get<std::string>()));
    const auto ours = norm.unnormalized(st.get("x0_norm").to_f32());
    const auto gold = st.get("x0_unnorm").to_f32();
    ASSERT_EQ(ours.size(), gold.size());
    for (size_t i = 0; i < gold.size(); ++i)
      err_unnorm = std::max(err_unnorm, static_cast<double>(std::abs(ours[i] - gold[i])));
    ++n_samp;
  }
  ASSERT_GT(n_samp, 0) << "sampling_cases.json lists no case with has_x0_unnorm (a "
                          "samp_*.safetensors with x0_norm and x0_unnorm would hold it)";
  EXPECT_LE(err_unnorm, kUnnormTol);

  const auto den_index = load_index("denoiser_cases.json");
  int n_den = 0;
  double err_tx = 0;
  for (const auto& c : den_index["configs"]) {
    const std::string name = c["name"];
    const auto den = io::SafeTensors::load(test::golden_path("denoiser_" + name + ".safetensors"));
    const auto io_st =
        io::SafeTensors::load(test::golden_path("denoiser_" + name + "_io.safetensors"));
    const auto norm = normalizer_of(den, "text_normalizer");
    const auto tx = norm.normalized(io_st.get("tx_raw").to_f32());
    const auto gold = io_st.get("tx").to_f32();
    const auto mask = io_st.get("tx_mask").to_i64();  // [B, K]
    ASSERT_EQ(tx.size(), gold.size());
    for (size_t i = 0; i < gold.size(); ++i)
      if (mask[i / norm.dim()] != 0)
        err_tx = std::max(err_tx, static_cast<double>(std::abs(tx[i] - gold[i])));
    ++n_den;
  }
  ASSERT_GT(n_den, 0) << "denoiser_cases.json lists no config (denoiser_X.safetensors and "
                         "denoiser_X_io.safetensors would hold one)";
  EXPECT_LE(err_tx, kTextTol);
  std::printf("[ golden  ] %d sampling cases x0_unnorm max err %.3g; %d denoiser cases tx %.3g\n",
              n_samp, err_unnorm, n_den, err_tx);
}
