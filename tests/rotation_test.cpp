#include "motion/rotation.h"

#include <gtest/gtest.h>

#include <random>

using namespace stmc::motion;

namespace {
double max_diff(const Mat3& a, const Mat3& b) {
  double d = 0;
  for (int i = 0; i < 9; ++i) d = std::max(d, std::abs(a.m[i] - b.m[i]));
  return d;
}
Vec3 random_aa(std::mt19937& rng, double max_angle) {
  std::normal_distribution<double> n;
  Vec3 axis{n(rng), n(rng), n(rng)};
  axis = (1.0 / norm(axis)) * axis;
  std::uniform_real_distribution<double> u(0, max_angle);
  return u(rng) * axis;
}
}  // namespace

TEST(Rotation, AxisAngleMatrixQuatRoundTrip) {
  std::mt19937 rng(1);
  for (int i = 0; i < 500; ++i) {
    const Vec3 aa = random_aa(rng, 3.1);
    const Mat3 r = axis_angle_to_matrix(aa);
    EXPECT_NEAR(det(r), 1.0, 1e-12);
    EXPECT_LT(max_diff(axis_angle_to_matrix(matrix_to_axis_angle(r)), r), 1e-10);
    EXPECT_LT(max_diff(quat_to_matrix(axis_angle_to_quat(aa)), r), 1e-12);
    EXPECT_LT(max_diff(quat_to_matrix(matrix_to_quat(r)), r), 1e-12);
    EXPECT_LT(max_diff(rotation_6d_to_matrix(matrix_to_6d(r).data()), r), 1e-12);
  }
}

TEST(Rotation, KnownValues) {
  const Mat3 r = axis_angle_to_matrix({0, 0, M_PI / 2});
  const Vec3 v = r * Vec3{1, 0, 0};
  EXPECT_NEAR(v[0], 0, 1e-15);
  EXPECT_NEAR(v[1], 1, 1e-15);
  EXPECT_LT(max_diff(axis_angle_to_matrix({0, 0, 0}), Mat3::identity()), 0.0 + 1e-300);
  EXPECT_LT(max_diff(rot_z(0.3) * rot_y(0.2) * rot_x(0.1), euler_to_matrix("ZYX", {0.3, 0.2, 0.1})),
            1e-15);
}

TEST(Rotation, EulerRoundTripAllOrders) {
  std::mt19937 rng(2);
  const char* orders[] = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"};
  for (const char* order : orders) {
    for (int i = 0; i < 200; ++i) {
      const Mat3 r = axis_angle_to_matrix(random_aa(rng, 3.1));
      const Vec3 e = matrix_to_euler(order, r);
      EXPECT_LT(max_diff(euler_to_matrix(order, e), r), 1e-10) << order;
    }
    // Gimbal lock: middle angle at +-90 degrees.
    const Mat3 g = euler_to_matrix(order, {0.4, M_PI / 2, -0.7});
    EXPECT_LT(max_diff(euler_to_matrix(order, matrix_to_euler(order, g)), g), 1e-9) << order;
  }
  const Mat3 r = rot_z(0.5) * rot_y(-0.3) * rot_x(0.2);
  const Vec3 zyx = matrix_to_euler_zyx(r);
  EXPECT_NEAR(zyx[0], 0.5, 1e-12);
  EXPECT_NEAR(zyx[1], -0.3, 1e-12);
  EXPECT_NEAR(zyx[2], 0.2, 1e-12);
}

TEST(Rotation, SixDGramSchmidtOnNonOrthonormalInput) {
  const double d6[6] = {2, 0, 0, 1, 3, 0};
  const Mat3 r = rotation_6d_to_matrix(d6);
  EXPECT_LT(max_diff(r, Mat3::identity()), 1e-15);
}

TEST(Rotation, SlerpEndpointsAndMidpoint) {
  const Quat a = axis_angle_to_quat({0, 0, 0});
  const Quat b = axis_angle_to_quat({0, 0, 2.0});
  const Vec3 mid = quat_to_axis_angle(quat_slerp(a, b, 0.5));
  EXPECT_NEAR(mid[2], 1.0, 1e-12);
  const Vec3 end = quat_to_axis_angle(quat_slerp(a, b, 1.0));
  EXPECT_NEAR(end[2], 2.0, 1e-12);
}
