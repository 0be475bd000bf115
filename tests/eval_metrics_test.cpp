// Realism and semantic metrics (src/eval/) on hand-made motions and embeddings with known
// answers, and the transition distance against every case of the golden metrics.json.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <random>

#include "core/file_util.h"
#include "eval/frechet_distance.h"
#include "eval/motion_metrics.h"
#include "eval/retrieval_metrics.h"
#include "io/safetensors.h"
#include "stmc/error.h"
#include "test_support.h"

namespace stmc::eval {
namespace {

using nlohmann::json;

// [T, 22, 3] zeros with joint j at height z (all j).
std::vector<double> still_joints(int n_frames, double z = 0.0) {
  std::vector<double> j(static_cast<size_t>(n_frames) * 22 * 3, 0.0);
  for (size_t i = 2; i < j.size(); i += 3) j[i] = z;
  return j;
}
double& at(std::vector<double>& j, int t, int joint, int c) {
  return j[(static_cast<size_t>(t) * 22 + joint) * 3 + c];
}
JointsView view(const std::vector<double>& j) {
  return JointsView{j.data(), static_cast<int>(j.size() / 66), 22};
}

TEST(TransitionDistance, GoldenMetricsJson) {
  const json doc = json::parse(core::read_file(test::golden_path("metrics.json")));
  const io::SafeTensors st = io::SafeTensors::load(test::golden_path("metrics.safetensors"));
  int n_cases = 0, n_points = 0;
  double worst = 0;
  for (const json& c : doc.at("cases")) {
    const std::string name = c.at("name");
    const io::TensorData& td = st.get(name + ".joints");
    const std::vector<double> joints = td.to_f64();
    const JointsView v{joints.data(), static_cast<int>(td.shape[0]), static_cast<int>(td.shape[1])};
    ASSERT_EQ(v.n_frames, c.at("T").get<int>()) << name;
    std::vector<int> points;
    std::vector<double> dist;
    double mean = 0;
    if (c.contains("points_only_text")) {
      points = quarter_points(v.n_frames);
      EXPECT_EQ(points, c.at("points_only_text").get<std::vector<int>>()) << name;
      dist = c.at("dist_cm_only_text").get<std::vector<double>>();
      mean = c.at("mean_cm_only_text");
    } else {
      std::vector<std::pair<int, int>> iv;
      for (const json& i : c.at("intervals")) iv.emplace_back(i[0].get<int>(), i[1].get<int>());
      points = interior_boundaries(iv, v.n_frames);
      EXPECT_EQ(points, c.at("points_all").get<std::vector<int>>()) << name;
      dist = c.at("dist_cm_all").get<std::vector<double>>();
      mean = c.at("mean_cm_all");
    }
    ASSERT_EQ(points.size(), dist.size()) << name;
    for (size_t k = 0; k < points.size(); ++k) {
      const double d = transition_distance_at(v, points[k]);
      EXPECT_NEAR(d, dist[k], 1e-9) << name << " point " << points[k];
      worst = std::max(worst, std::abs(d - dist[k]));
      ++n_points;
    }
    EXPECT_NEAR(transition_distance(v, points), mean, 1e-9) << name;
    ++n_cases;
  }
  EXPECT_GT(n_cases, 0) << "metrics.json lists no cases (metrics.safetensors would hold their "
                           "NAME.joints)";
  std::printf("[ golden  ] %d transition cases, %d points, max |err| %.2e cm\n", n_cases, n_points,
              worst);
}

TEST(TransitionDistance, HandMade) {
  std::vector<double> j = still_joints(4);
  // Frame 2 onward: the whole body translated by 3 m (pelvis-relative: nothing moves) and joint
  // 5 raised by a further 22 cm (relative: 0.22 m for one joint of 22 -> 1 cm).
  for (int t = 2; t < 4; ++t)
    for (int k = 0; k < 22; ++k) at(j, t, k, 0) += 3.0;
  for (int t = 2; t < 4; ++t) at(j, t, 5, 2) += 0.22;
  EXPECT_NEAR(transition_distance_at(view(j), 2), 1.0, 1e-12);
  EXPECT_NEAR(transition_distance_at(view(j), 3), 0.0, 1e-12);
  EXPECT_NEAR(transition_distance(view(j), {2, 3}), 0.5, 1e-12);
  EXPECT_TRUE(std::isnan(transition_distance(view(j), {})));
  EXPECT_THROW(transition_distance_at(view(j), 0), Error);
  EXPECT_THROW(transition_distance_at(view(j), 4), Error);
  EXPECT_EQ(interior_boundaries({{0, 10}, {10, 20}, {3, 10}, {0, 20}}, 20),
            (std::vector<int>{3, 10}));
  EXPECT_EQ(quarter_points(196), (std::vector<int>{49, 98, 147}));
}

TEST(FootSkating, PlantedSlidingAndLifted) {
  const double fps = 20;
  // Planted feet (on the floor, not moving): 0 cm/s, every pair in contact.
  std::vector<double> j = still_joints(10, 0.8);
  for (int t = 0; t < 10; ++t) at(j, t, 10, 2) = at(j, t, 11, 2) = 0.0;
  FootSkating s = foot_skating(view(j), fps);
  EXPECT_EQ(s.contact_pairs, 18);
  EXPECT_NEAR(s.speed_cm_s, 0.0, 1e-12);
  // The left foot slides at 1 m/s (5 cm per frame) along x and y (3-4-5): 100 cm/s on its 9
  // pairs, 0 on the right's -> mean 50 cm/s, half the pairs sliding.
  for (int t = 0; t < 10; ++t) {
    at(j, t, 10, 0) = 0.03 * t;
    at(j, t, 10, 1) = 0.04 * t;
  }
  s = foot_skating(view(j), fps);
  EXPECT_NEAR(s.speed_cm_s, 50.0, 1e-9);
  EXPECT_NEAR(s.sliding_ratio, 0.5, 1e-12);
  // Lifted 20 cm above the floor, the sliding foot is not in contact: only the planted one counts.
  for (int t = 0; t < 10; ++t) at(j, t, 10, 2) = 0.2;
  s = foot_skating(view(j), fps);
  EXPECT_EQ(s.contact_pairs, 9);
  EXPECT_NEAR(s.speed_cm_s, 0.0, 1e-12);
}

TEST(SeamJerk, ConstantVelocityAndJump) {
  const double fps = 20;
  std::vector<double> j = still_joints(30, 0.5);
  for (int t = 0; t < 30; ++t)
    for (int k = 0; k < 22; ++k) at(j, t, k, 0) += 0.07 * t;  // 1.4 m/s: no jerk
  EXPECT_NEAR(seam_peak_jerk(view(j), {15}, fps), 0.0, 1e-6);
  // Every joint jumps by d = 1 cm at frame 15: third differences d, -2d, d -> peak 2·d·fps³.
  for (int t = 15; t < 30; ++t)
    for (int k = 0; k < 22; ++k) at(j, t, k, 1) += 0.01;
  EXPECT_NEAR(seam_peak_jerk(view(j), {15}, fps), 2 * 0.01 * fps * fps * fps, 1e-6);
  // A window that stops before the jump sees nothing.
  EXPECT_NEAR(seam_peak_jerk(view(j), {5}, fps, 2), 0.0, 1e-6);
}

TEST(FrechetDistance, KnownAnswers) {
  // Identical samples: 0.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01;
  const int dim = 6, n = 400;
  std::vector<double> a(static_cast<size_t>(n) * dim);
  for (double& x : a) x = n01(rng);
  const GaussianStats sa = gaussian_stats(a, dim);
  EXPECT_NEAR(frechet_distance(sa, sa), 0.0, 1e-9);
  // Hand-made statistics: diagonal covariances commute, so
  // d = ‖μ₁−μ₂‖² + Σ (σ₁ − σ₂)² = (1 + 4) + ((2 − 1)² + (3 − 1)²) = 10.
  GaussianStats p{2, 10, {0, 0}, {4, 0, 0, 9}}, q{2, 10, {1, 2}, {1, 0, 0, 1}};
  EXPECT_NEAR(frechet_distance(p, q), 10.0, 1e-9);
  EXPECT_NEAR(frechet_distance(q, p), 10.0, 1e-9);
  // Rotating both Gaussians by the same rotation leaves the distance unchanged (the covariances
  // are no longer diagonal, so the matrix square roots are exercised).
  const double c = std::cos(0.6), s = std::sin(0.6);
  auto rot = [&](const GaussianStats& g) {
    GaussianStats r = g;
    const double R[4] = {c, -s, s, c};
    r.mean = {R[0] * g.mean[0] + R[1] * g.mean[1], R[2] * g.mean[0] + R[3] * g.mean[1]};
    for (int i = 0; i < 2; ++i)
      for (int k = 0; k < 2; ++k) {
        double x = 0;
        for (int u = 0; u < 2; ++u)
          for (int v = 0; v < 2; ++v) x += R[i * 2 + u] * g.cov[u * 2 + v] * R[k * 2 + v];
        r.cov[i * 2 + k] = x;
      }
    return r;
  };
  EXPECT_NEAR(frechet_distance(rot(p), rot(q)), 10.0, 1e-9);
  // Sample statistics: mean and unbiased covariance of 4 points.
  const GaussianStats g = gaussian_stats({0, 0, 2, 0, 0, 2, 2, 2}, 2);
  EXPECT_DOUBLE_EQ(g.mean[0], 1.0);
  EXPECT_NEAR(g.cov[0], 4.0 / 3.0, 1e-12);
  EXPECT_NEAR(g.cov[1], 0.0, 1e-12);
  EXPECT_THROW(gaussian_stats({1, 2}, 2), Error);
}

TEST(SymmetricEigen, ReconstructsMatrix) {
  const std::vector<double> m = {4, 1, 2, 1, 3, 0.5, 2, 0.5, 5};
  std::vector<double> w, v;
  symmetric_eigen(m, 3, &w, &v);
  ASSERT_EQ(w.size(), 3u);
  EXPECT_LE(w[0], w[1]);
  EXPECT_LE(w[1], w[2]);
  EXPECT_NEAR(w[0] + w[1] + w[2], 12.0, 1e-9);  // trace
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double x = 0;
      for (int k = 0; k < 3; ++k) x += v[i * 3 + k] * w[k] * v[j * 3 + k];
      EXPECT_NEAR(x, m[i * 3 + j], 1e-9);
    }
}

TEST(SemanticScores, HandMadeEmbeddings) {
  // Three texts along the axes; crop 0 is text 0 exactly, crop 1 is between texts 1 and 2 but
  // nearer 2 while labelled 1 (rank 1: R@3 only), crop 2 is opposite its text 0 (rank 2).
  Embeddings texts{3, {1, 0, 0, 0, 1, 0, 0, 0, 1}};
  Embeddings gt = texts;
  Embeddings crops{3, {2, 0, 0, 0, 0.6, 0.8, -1, 0.1, 0.2}};
  const SemanticScores s = semantic_scores(crops, texts, gt, {0, 1, 0});
  EXPECT_EQ(s.count, 3);
  EXPECT_NEAR(s.r1, 100.0 / 3, 1e-9);
  EXPECT_NEAR(s.r3, 100.0, 1e-9);
  const double cos2 = -1 / std::sqrt(1.0 + 0.01 + 0.04);
  EXPECT_NEAR(s.m2t, ((1 + 1) / 2.0 + (0.6 + 1) / 2 + (cos2 + 1) / 2) / 3, 1e-12);
  EXPECT_NEAR(s.m2m, s.m2t, 1e-12);  // gt == texts here
  EXPECT_EQ(retrieval_rank(crops.row(2), texts, 0), 2);
  EXPECT_THROW(semantic_scores(crops, texts, gt, {0, 1, 3}), Error);
  // l2_normalized keeps directions.
  const Embeddings u = l2_normalized(crops);
  EXPECT_NEAR(u.rows[0], 1.0, 1e-12);
  EXPECT_NEAR(u.rows[4] * u.rows[4] + u.rows[5] * u.rows[5], 1.0, 1e-12);
}

TEST(RandomCropStarts, InRangeSeededAndShortMotions) {
  const std::vector<int> a = random_crop_starts(300, 100, 5, 42);
  ASSERT_EQ(a.size(), 5u);
  for (int s : a) {
    EXPECT_GE(s, 0);
    EXPECT_LE(s, 200);
  }
  EXPECT_EQ(a, random_crop_starts(300, 100, 5, 42));
  EXPECT_NE(a, random_crop_starts(300, 100, 5, 43));
  EXPECT_EQ(random_crop_starts(80, 100, 5, 1), std::vector<int>(5, 0));
}

}  // namespace
}  // namespace stmc::eval
