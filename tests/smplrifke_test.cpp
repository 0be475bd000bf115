// Properties of the smplrifke encoder/decoder on our own synthetic motions (no golden data).
#include "motion/smplrifke.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "motion_test_util.h"
#include "stmc/error.h"

using namespace stmc;
namespace rifke = stmc::motion::smplrifke;
using test::max_abs_diff;
using test::max_rotation_diff;

namespace {

double wrap(double a) {
  return std::atan2(std::sin(a), std::cos(a));
}

// Input joints minus the ground (min z) and the initial pelvis XY: what decode returns.
std::vector<double> canonical_joints(std::vector<double> j) {
  double ground = INFINITY;
  for (size_t i = 2; i < j.size(); i += 3) ground = std::min(ground, j[i]);
  const double x0 = j[0], y0 = j[1];
  for (size_t i = 0; i < j.size(); i += 3) {
    j[i] -= x0;
    j[i + 1] -= y0;
    j[i + 2] -= ground;
  }
  return j;
}

}  // namespace

TEST(SmplRifke, RoundTripOnRandomMotions) {
  int n = 0;
  double je = 0, re = 0;
  for (unsigned seed = 1; seed <= 12; ++seed) {
    const int t = 2 + static_cast<int>(seed * 17 % 90);  // includes short sequences
    const double h0 = -3.0 + 0.5 * seed, rate = 0.3 * std::sin(seed);
    const auto m = test::synth_motion(t, seed, [&](int f) { return h0 + rate * f; });
    const auto feats = rifke::encode(m.poses, m.joints, t);
    ASSERT_EQ(feats.size(), static_cast<size_t>(t) * rifke::kNumFeats);
    const auto dec = rifke::decode(feats, m.heading[0]);
    ASSERT_EQ(dec.n_frames, t);
    je = std::max(je, max_abs_diff(dec.joints, canonical_joints(m.joints)));
    re = std::max(re, max_rotation_diff(dec.poses, m.poses));
    // trans is the decoded pelvis.
    for (int f = 0; f < t; ++f)
      for (int k = 0; k < 3; ++k) ASSERT_EQ(dec.trans[f * 3 + k], dec.joints[f * 72 + k]);
    ++n;
  }
  EXPECT_LE(je, 1e-11);
  EXPECT_LE(re, 1e-11);
  std::printf("[ props   ] %d random round trips: joints max err %.3g m, rotations %.3g\n", n, je,
              re);
}

// A constant turn rate gives a constant, wrapped heading velocity, including the extrapolated
// last frame, even when the heading passes +-pi many times or the rate itself exceeds pi.
TEST(SmplRifke, ConstantTurnRateGivesConstantWrappedDeltaHeading) {
  const double rates[] = {0.05, -0.11, 2.9, 4.0, -5.5};
  double err = 0;
  for (double rate : rates) {
    const int t = 80;
    const auto m = test::synth_motion(t, 7, [&](int f) { return 3.0 + rate * f; });
    const auto feats = rifke::encode(m.poses, m.joints, t);
    for (int f = 0; f < t; ++f)
      err = std::max(err, std::abs(feats[f * rifke::kNumFeats + rifke::kVelHeading] - wrap(rate)));
  }
  EXPECT_LE(err, 1e-12);
  std::printf("[ props   ] constant turn rates: max |dheading - wrap(rate)| %.3g\n", err);
}

// A constant turn acceleration is extrapolated exactly to the last frame
// (reference: vel[-1] (vel[-1] vel[-2]^T), i.e. 2 d[-2] - d[-3] in angles, wrapped).
TEST(SmplRifke, TurnAccelerationIsExtrapolated) {
  const int t = 40;
  const double acc = 0.004;  // rad/frame^2; the rate reaches 0.16 rad/frame
  const auto m = test::synth_motion(t, 13, [&](int f) { return 2.5 + 0.5 * acc * f * f; });
  const auto feats = rifke::encode(m.poses, m.joints, t);
  for (int f = 0; f < t; ++f) {
    const double expected = wrap(0.5 * acc * ((f + 1.0) * (f + 1.0) - f * f));
    EXPECT_NEAR(feats[f * rifke::kNumFeats + rifke::kVelHeading], expected, 1e-12) << f;
  }
}

// The features do not depend on where the motion is in the world: a rotation about Z plus a
// translation (vertical included) of the whole motion changes nothing.
TEST(SmplRifke, InvariantToWorldHeadingAndPosition) {
  const int t = 50;
  const auto base = test::synth_motion(t, 3, [](int f) { return 0.4 - 0.08 * f; });
  const auto ref = rifke::encode(base.poses, base.joints, t);
  double err = 0;
  for (double phi : {0.7, 3.1, -2.4}) {
    const motion::Mat3 rz = motion::rot_z(phi);
    auto poses = base.poses;
    auto joints = base.joints;
    for (int f = 0; f < t; ++f) {
      double* aa = poses.data() + f * 66;
      const auto r =
          motion::matrix_to_axis_angle(rz * motion::axis_angle_to_matrix({aa[0], aa[1], aa[2]}));
      std::copy(r.begin(), r.end(), aa);
    }
    for (size_t i = 0; i < joints.size(); i += 3) {
      const auto p = rz * motion::Vec3{joints[i], joints[i + 1], joints[i + 2]};
      joints[i] = p[0] + 12.5;
      joints[i + 1] = p[1] - 3.0;
      joints[i + 2] = p[2] + 0.75;
    }
    err = std::max(err, max_abs_diff(rifke::encode(poses, joints, t), ref));
  }
  EXPECT_LE(err, 1e-12);
}

// Layout: feature 0 is the pelvis height above the lowest joint; local joints have the pelvis
// as origin; a constant-acceleration pelvis path is extrapolated exactly.
TEST(SmplRifke, FeatureLayoutAndExtrapolation) {
  const int t = 30;
  auto m = test::synth_motion(t, 5, [](int) { return 0.0; });
  // Replace the pelvis path by (0.01 f^2, 0.4) (constant acceleration), keeping the body shape.
  for (int f = 0; f < t; ++f) {
    const double dx = 0.01 * f * f - m.joints[f * 72], dy = 0.4 - m.joints[f * 72 + 1];
    for (int j = 0; j < kNumJoints; ++j) {
      m.joints[(f * kNumJoints + j) * 3] += dx;
      m.joints[(f * kNumJoints + j) * 3 + 1] += dy;
    }
  }
  const auto feats = rifke::encode(m.poses, m.joints, t);
  double ground = INFINITY;
  for (size_t i = 2; i < m.joints.size(); i += 3) ground = std::min(ground, m.joints[i]);
  for (int f = 0; f < t; ++f) {
    const double* x = feats.data() + f * rifke::kNumFeats;
    EXPECT_NEAR(x[rifke::kRootHeight], m.joints[f * 72 + 2] - ground, 1e-14);
    // Heading 0: the heading frame is the world frame, so the local XY velocity is the world one.
    EXPECT_NEAR(x[rifke::kVelXY], 0.01 * (2 * f + 1), 1e-12) << f;
    EXPECT_NEAR(x[rifke::kVelXY + 1], 0.0, 1e-12);
    EXPECT_NEAR(x[rifke::kLocalJoints + 2], m.joints[f * 72 + 5] - m.joints[f * 72 + 2], 1e-14);
  }
}

// T = 2 is accepted with zero-acceleration extrapolation (the reference needs T >= 3); T < 2 is
// rejected. Decoding accepts T = 1.
TEST(SmplRifke, ShortSequences) {
  const auto m = test::synth_motion(2, 9, [](int f) { return 1.0 + 0.2 * f; });
  const auto feats = rifke::encode(m.poses, m.joints, 2);
  // The last world-frame velocities repeat the first ones (the local ones differ by the turn).
  EXPECT_NEAR(feats[rifke::kNumFeats + rifke::kVelHeading], feats[rifke::kVelHeading], 1e-15);
  EXPECT_NEAR(feats[rifke::kVelHeading], 0.2, 1e-12);
  for (int f = 0; f < 2; ++f) {
    const double* x = feats.data() + f * rifke::kNumFeats;
    const auto v =
        motion::rot_z(m.heading[f]) * motion::Vec3{x[rifke::kVelXY], x[rifke::kVelXY + 1], 0};
    EXPECT_NEAR(v[0], m.joints[72] - m.joints[0], 1e-14);
    EXPECT_NEAR(v[1], m.joints[73] - m.joints[1], 1e-14);
  }
  const auto dec = rifke::decode(feats, m.heading[0]);
  EXPECT_LE(max_abs_diff(dec.joints, canonical_joints(m.joints)), 1e-12);

  EXPECT_THROW(rifke::encode(std::vector<double>(66), std::vector<double>(72), 1), Error);
  EXPECT_THROW(rifke::encode(std::vector<double>(), std::vector<double>(), 0), Error);

  // One frame: heading = first_angle, pelvis at (0, 0, height).
  std::vector<double> one(feats.begin(), feats.begin() + rifke::kNumFeats);
  const auto d1 = rifke::decode(one, 0.3);
  ASSERT_EQ(d1.n_frames, 1);
  EXPECT_EQ(d1.trans[0], 0.0);
  EXPECT_EQ(d1.trans[2], one[rifke::kRootHeight]);
  const auto l = motion::Vec3{one[rifke::kLocalJoints], one[rifke::kLocalJoints + 1], 0.0};
  const auto w = motion::rot_z(0.3) * l;
  EXPECT_NEAR(d1.joints[3], w[0], 1e-15);
  EXPECT_NEAR(d1.joints[4], w[1], 1e-15);
}

TEST(SmplRifke, FloatInputAndMotionOutput) {
  const int t = 25;
  const auto m = test::synth_motion(t, 11, [](int f) { return -1.0 + 0.05 * f; });
  const auto feats = rifke::encode(m.poses, m.joints, t);
  std::vector<float> ff(feats.begin(), feats.end());
  const std::vector<double> widened(ff.begin(), ff.end());
  const auto a = rifke::decode(ff, 0.5);
  const auto b = rifke::decode(widened, 0.5);
  EXPECT_EQ(a.joints, b.joints);
  EXPECT_EQ(a.poses, b.poses);
  const Motion mo = rifke::decode_motion(ff.data(), t);
  EXPECT_EQ(mo.fps, 20.0);
  EXPECT_EQ(mo.n_frames, t);
  EXPECT_NO_THROW(mo.validate());
  EXPECT_EQ(mo.joints, rifke::decode(ff).joints);  // default first angle: pi
  // The default is pi (extract_joints), not the reference function's 0.
  EXPECT_NE(rifke::decode(ff).joints, rifke::decode(ff, 0.0).joints);
  // encode(Motion) re-encodes the decoded motion to the same features (heading-invariant
  // features; the extrapolated last velocities are recomputed from the decoded trajectory).
  const auto re = rifke::encode(mo);
  double err = 0;
  for (int f = 0; f + 1 < t; ++f)
    for (int k = 0; k < rifke::kNumFeats; ++k)
      err =
          std::max(err, std::abs(re[f * rifke::kNumFeats + k] - widened[f * rifke::kNumFeats + k]));
  EXPECT_LE(err, 1e-6);  // the float rounding of the input makes 6D rows slightly non-unit
}

TEST(SmplRifke, RejectsBadInput) {
  std::vector<double> f(3 * rifke::kNumFeats, 0.0);
  EXPECT_THROW(rifke::decode(std::vector<double>(204)), Error);
  EXPECT_THROW(rifke::decode(std::vector<double>()), Error);
  f[rifke::kNumFeats + 7] = NAN;
  try {
    rifke::decode(f);
    FAIL() << "NaN accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find("frame 1, element 7"), std::string::npos) << e.what();
  }
  EXPECT_THROW(rifke::encode(std::vector<double>(66 * 3), std::vector<double>(72 * 2), 3), Error);
  std::vector<double> joints(72 * 3, 0.0);
  joints[100] = INFINITY;
  EXPECT_THROW(rifke::encode(std::vector<double>(66 * 3), joints, 3), Error);
}
