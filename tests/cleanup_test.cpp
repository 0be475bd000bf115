// clean_motion (stmc/cleanup.h): one skeleton, foot contacts held by leg IK, floor penetration.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "eval/motion_metrics.h"
#include "io/bvh_writer.h"
#include "motion/pose_fit.h"
#include "motion/rest_pose.h"
#include "motion/rotation.h"
#include "motion/skeleton.h"
#include "stmc/cleanup.h"
#include "stmc/error.h"

namespace stmc {
namespace {

using namespace motion;  // Vec3/Mat3 arithmetic
using motion::Mat3;
using motion::Vec3;

constexpr double kFps = 20.0;

// A motion built by FK on the default skeleton: both knees bent, the left foot on the floor and
// slowly sliding back and forth (the left hip turns by up to `slide_rad`), the right leg lifted
// and swinging fast. Lowest joint over the motion at `lowest_z`.
Motion standing_motion(int n, double slide_rad, double lowest_z = 0.01) {
  const auto offsets = motion::rest_offsets(motion::default_bone_lengths());
  std::vector<motion::FrameRotations> globals(n);
  std::vector<double> trans(3 * n, 0.0);
  for (int t = 0; t < n; ++t) {
    std::array<Mat3, kNumBodyJoints> local;
    const double ph = 2 * M_PI * t / n;
    local[1] = motion::rot_x(-0.25 + slide_rad * std::sin(ph));  // left hip
    local[4] = motion::rot_x(0.5);                               // left knee
    local[7] = motion::rot_x(-0.25 - slide_rad * std::sin(ph));  // left ankle: foot flat
    local[2] = motion::rot_x(-1.2 + 0.3 * std::sin(3 * ph));     // right hip: thigh forward
    local[5] = motion::rot_x(1.2);                               // right knee
    auto& g = globals[t];
    for (int j = 0; j < kNumBodyJoints; ++j)
      g[j] = j == 0 ? local[0] : g[motion::kSmplParents[j]] * local[j];
    trans[3 * t] = 0.001 * t;  // a slow drift of the pelvis, so nothing is static
  }
  auto joints = motion::skeleton_positions(globals, trans, offsets);
  double lo = INFINITY;
  for (size_t i = 2; i < joints.size(); i += 3) lo = std::min(lo, joints[i]);
  for (int t = 0; t < n; ++t) trans[3 * t + 2] = lowest_z - lo;
  Motion m;
  m.fps = kFps;
  m.n_frames = n;
  m.trans = trans;
  m.joints = motion::skeleton_positions(globals, trans, offsets);
  m.poses.resize(static_cast<size_t>(n) * kNumBodyJoints * 3);
  for (int t = 0; t < n; ++t)
    for (int j = 0; j < kNumBodyJoints; ++j) {
      const Mat3 l = j == 0
                         ? globals[t][0]
                         : motion::transpose(globals[t][motion::kSmplParents[j]]) * globals[t][j];
      const Vec3 aa = motion::matrix_to_axis_angle(l);
      for (int c = 0; c < 3; ++c)
        m.poses[(static_cast<size_t>(t) * kNumBodyJoints + j) * 3 + c] = aa[c];
    }
  return m;
}

Vec3 joint(const Motion& m, int t, int j) {
  const double* p = &m.joints[(static_cast<size_t>(t) * kNumJoints + j) * 3];
  return {p[0], p[1], p[2]};
}

double horizontal_range(const Motion& m, int j, int t0, int t1) {
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (int t = t0; t < t1; ++t) {
    const Vec3 p = joint(m, t, j);
    x0 = std::min(x0, p[0]), x1 = std::max(x1, p[0]);
    y0 = std::min(y0, p[1]), y1 = std::max(y1, p[1]);
  }
  return std::hypot(x1 - x0, y1 - y0);
}

double max_bone_length_change(const Motion& m) {
  double worst = 0;
  for (int j = 1; j < kNumJoints; ++j) {
    const int p = motion::kSmplParents[j];
    const double l0 = motion::norm(joint(m, 0, j) - joint(m, 0, p));
    for (int t = 1; t < m.n_frames; ++t)
      worst = std::max(worst, std::abs(motion::norm(joint(m, t, j) - joint(m, t, p)) - l0));
  }
  return worst;
}

TEST(Cleanup, SlidingPlantedFootIsHeld) {
  const Motion raw = standing_motion(120, 0.08);
  // The fixture's left foot slides by centimetres while it is on the floor.
  ASSERT_GT(horizontal_range(raw, 10, 0, 120), 0.05);
  ASSERT_LT(joint(raw, 0, 10)[2], 0.05);
  Motion m = raw;
  const CleanupReport r = clean_motion(m);
  EXPECT_TRUE(r.feet);
  EXPECT_GE(r.contacts, 1);
  EXPECT_GT(r.contact_fraction[0], 0.9);
  EXPECT_EQ(r.contact_fraction[1], 0.0);
  // Held: the left ankle and toe stay within a millimetre over the whole contact.
  EXPECT_LT(horizontal_range(m, 7, 0, 120), 1e-3);
  EXPECT_LT(horizontal_range(m, 10, 0, 120), 1e-3);
  EXPECT_GT(r.max_foot_shift_cm, 2.0);
}

TEST(Cleanup, SwingingFootIsUntouched) {
  const Motion raw = standing_motion(120, 0.08);
  Motion skeleton_only = raw, cleaned = raw;
  CleanupOptions no_feet;
  no_feet.feet = false;
  clean_motion(skeleton_only, no_feet);
  clean_motion(cleaned);
  // The right leg (hip 2, knee 5, ankle 8, toe 11) never touches the floor: exactly as it was.
  for (int t = 0; t < raw.n_frames; ++t)
    for (int j : {2, 5, 8, 11}) {
      const Vec3 a = joint(skeleton_only, t, j), b = joint(cleaned, t, j);
      for (int c = 0; c < 3; ++c) ASSERT_EQ(a[c], b[c]) << "frame " << t << " joint " << j;
    }
  EXPECT_EQ(skeleton_only.trans, cleaned.trans);
}

TEST(Cleanup, FramesAwayFromContactsAreUnchanged) {
  // The whole body in the air except a contact in the middle third.
  Motion raw = standing_motion(150, 0.08);
  for (int t = 0; t < raw.n_frames; ++t) {
    const double lift = (t >= 50 && t < 100) ? 0.0 : 0.3;
    raw.trans[3 * t + 2] += lift;
    for (int j = 0; j < kNumJoints; ++j)
      raw.joints[(static_cast<size_t>(t) * kNumJoints + j) * 3 + 2] += lift;
  }
  Motion skeleton_only = raw, cleaned = raw;
  CleanupOptions no_feet;
  no_feet.feet = false;
  clean_motion(skeleton_only, no_feet);
  const CleanupReport r = clean_motion(cleaned);
  EXPECT_GE(r.contacts, 1);
  const int blend = static_cast<int>(std::lround(CleanupOptions{}.blend_s * kFps));
  int changed = 0;
  for (int t = 0; t < raw.n_frames; ++t) {
    bool same = true;
    for (size_t i = 0; i < kNumJoints * 3; ++i)
      same = same &&
             skeleton_only.joints[t * kNumJoints * 3 + i] == cleaned.joints[t * kNumJoints * 3 + i];
    if (t < 50 - 2 * blend || t >= 100 + 2 * blend) {
      EXPECT_TRUE(same) << "frame " << t << " is far from the contact and changed";
    }
    changed += same ? 0 : 1;
  }
  EXPECT_GT(changed, 30);
  EXPECT_EQ(r.changed_frames, changed);
}

// Moves the whole body by (0, y[t], 0): the standing left foot is dragged along the floor.
Motion dragged(Motion m, const std::vector<double>& y) {
  for (int t = 0; t < m.n_frames; ++t) {
    m.trans[3 * t + 1] += y[t];
    for (int j = 0; j < kNumJoints; ++j)
      m.joints[(static_cast<size_t>(t) * kNumJoints + j) * 3 + 1] += y[t];
  }
  return m;
}

double skating(const Motion& m) {
  return eval::foot_skating({m.joints.data(), m.n_frames, kNumJoints}, m.fps).speed_cm_s;
}

TEST(Cleanup, SkiddingFootIsSetDownWhereItStops) {
  // Three steps: the body glides 0.6 m at 3 m/s (10 frames), then stands for 30 frames; the
  // left foot skids along the floor each time, as decoded feet do.
  std::vector<double> y;
  double pos = 0;
  for (int step = 0; step < 3; ++step) {
    for (int k = 0; k < 10; ++k) y.push_back(pos -= 0.06);
    for (int k = 0; k < 30; ++k) y.push_back(pos);
  }
  const Motion raw = dragged(standing_motion(static_cast<int>(y.size()), 0.0), y);
  ASSERT_GT(skating(raw), 25.0);
  Motion m = raw;
  const CleanupReport r = clean_motion(m);
  EXPECT_GE(r.contacts, 3);
  EXPECT_GT(r.lifted_frames, 0);
  EXPECT_LT(skating(m), 5.0) << "before: " << skating(raw);
  // While standing the foot does not move; it is never moved farther than the held limit.
  for (int step = 0; step < 3; ++step)
    EXPECT_LT(horizontal_range(m, 10, step * 40 + 14, step * 40 + 36), 1e-3) << step;
  EXPECT_LT(r.max_foot_shift_cm, 25.0);
  EXPECT_LT(max_bone_length_change(m), 1e-5);
}

TEST(Cleanup, DraggedFootIsMovedAtMostTheHoldLimit) {
  // The body moves 2.4 m at 0.4 m/s with the left foot on the floor all along: no anchor can
  // hold it; the clean-up may not pull the leg farther than its limits.
  std::vector<double> y;
  for (int t = 0; t < 120; ++t) y.push_back(-0.02 * t);
  Motion m = dragged(standing_motion(120, 0.0), y);
  const CleanupReport r = clean_motion(m);
  EXPECT_LE(r.max_foot_shift_cm, 25.0);
  EXPECT_LE(r.max_root_shift_cm, 6.0 + 1e-6);
  EXPECT_LT(max_bone_length_change(m), 1e-5);
  double lo = INFINITY;
  for (size_t i = 2; i < m.joints.size(); i += 3) lo = std::min(lo, m.joints[i]);
  EXPECT_GE(lo, -1e-6);
}

TEST(Cleanup, BoneLengthsStayFixed) {
  Motion m = standing_motion(100, 0.15);
  clean_motion(m);
  EXPECT_LT(max_bone_length_change(m), 1e-5);
}

TEST(Cleanup, PenetrationIsLiftedOut) {
  Motion m = standing_motion(100, 0.08, -0.03);  // the lowest joint 3 cm under the floor
  const CleanupReport r = clean_motion(m);
  double lo = INFINITY;
  for (size_t i = 2; i < m.joints.size(); i += 3) lo = std::min(lo, m.joints[i]);
  EXPECT_GE(lo, -1e-6);
  EXPECT_GE(r.max_root_shift_cm, 2.9);
  EXPECT_LT(max_bone_length_change(m), 1e-5);
}

TEST(Cleanup, OneSkeletonMakesExportsExact) {
  // Decoded joints with bone lengths that vary over time (noise on every joint).
  Motion m = standing_motion(80, 0.1);
  uint32_t state = 12345;
  for (double& v : m.joints) {
    state = state * 1664525u + 1013904223u;
    v += 0.01 * (static_cast<double>(state >> 8) / (1u << 24) - 0.5);
  }
  ASSERT_GT(motion::fit_skeleton(m).max_joint_error_m, 0.003);
  for (SkeletonSource src : {SkeletonSource::kFitJoints, SkeletonSource::kRotations}) {
    for (bool feet : {false, true}) {
      Motion c = m;
      CleanupOptions o;
      o.skeleton = src;
      o.feet = feet;
      const CleanupReport r = clean_motion(c, o);
      EXPECT_GT(r.bone_length_variation_cm, 0.5);
      EXPECT_LT(max_bone_length_change(c), 1e-5);
      // What the BVH and glTF writers fit is the motion's own skeleton: no mismatch left.
      EXPECT_LT(motion::fit_skeleton(c).max_joint_error_m, 1e-6)
          << skeleton_source_name(src) << " feet " << feet;
      io::BvhWriteReport rep;
      io::write_bvh(c, &rep);
      EXPECT_LT(rep.max_joint_error_m, 1e-5);
    }
  }
}

TEST(Cleanup, RotationsSourceKeepsTheDecodedRotations) {
  Motion m = standing_motion(40, 0.1);
  for (size_t i = 0; i < m.joints.size(); ++i) m.joints[i] += (i % 7 == 0) ? 0.02 : 0.0;
  Motion c = m;
  CleanupOptions o;
  o.skeleton = SkeletonSource::kRotations;
  o.rotation_smoothing = 0;
  o.feet = false;
  clean_motion(c, o);
  for (size_t i = 0; i < m.poses.size(); ++i) EXPECT_NEAR(c.poses[i], m.poses[i], 1e-9) << i;
}

TEST(Cleanup, RotationSmoothingRemovesJitterAndKeepsSteadyTurns) {
  // The left elbow turns at a steady 1 rad/s; jitter of +-0.05 rad every other frame on top.
  auto make = [](double jitter) {
    Motion m = standing_motion(60, 0.0);
    for (int t = 0; t < m.n_frames; ++t) {
      double* p = &m.poses[(static_cast<size_t>(t) * kNumBodyJoints + 18) * 3];
      p[0] = 0.2 + t / 20.0 + (t % 2 ? jitter : -jitter), p[1] = 0, p[2] = 0;
    }
    return m;
  };
  CleanupOptions o;
  o.feet = false;
  Motion steady = make(0.0), noisy = make(0.05);
  clean_motion(steady, o);
  clean_motion(noisy, o);
  for (int t = 1; t + 1 < 60; ++t) {
    const double* s = &steady.poses[(static_cast<size_t>(t) * kNumBodyJoints + 18) * 3];
    const double* n = &noisy.poses[(static_cast<size_t>(t) * kNumBodyJoints + 18) * 3];
    EXPECT_NEAR(s[0], 0.2 + t / 20.0, 1e-3) << t;  // a steady turn is kept
    EXPECT_NEAR(n[0], 0.2 + t / 20.0, 1e-3) << t;  // the alternating jitter is gone
  }
}

// A loop (wrap): the smoothing reads across the seam, so the last frame takes in the first and
// the first the last; without wrap the ends see only themselves on their outer side.
TEST(Cleanup, LoopSmoothingWrapsAroundTheSeam) {
  auto make = [] {
    Motion m = standing_motion(40, 0.0);
    for (int t = 0; t < m.n_frames; ++t) {
      double* p = &m.poses[(static_cast<size_t>(t) * kNumBodyJoints + 18) * 3];
      p[0] = t == 0 ? 0.6 : 0.2, p[1] = 0, p[2] = 0;  // the left elbow: frame 0 differs
    }
    return m;
  };
  CleanupOptions o;
  o.feet = false;
  Motion open = make(), loop = make();
  clean_motion(open, o);
  o.wrap = true;
  clean_motion(loop, o);
  const auto elbow = [](const Motion& m, int t) {
    return m.poses[(static_cast<size_t>(t) * kNumBodyJoints + 18) * 3];
  };
  const int last = open.n_frames - 1;
  EXPECT_NEAR(elbow(open, last), 0.2, 1e-9);  // its neighbours are 0.2 and itself
  EXPECT_NEAR(elbow(loop, last), 0.3, 2e-3);  // 0.25·0.2 + 0.5·0.2 + 0.25·0.6
  // Frame 0: 0.25·0.2 + 0.5·0.6 + 0.25·0.2 = 0.4 with the wrap; 0.25·0.6 + 0.5·0.6 + 0.25·0.2 =
  // 0.5 without (its outer neighbour is itself).
  EXPECT_NEAR(elbow(loop, 0), 0.4, 2e-3);
  EXPECT_NEAR(elbow(open, 0), 0.5, 2e-3);
  for (int t = 2; t + 2 < open.n_frames; ++t) EXPECT_NEAR(elbow(loop, t), elbow(open, t), 1e-12);
}

TEST(Cleanup, RejectsBadOptionsAndMotions) {
  Motion m = standing_motion(20, 0.0);
  CleanupOptions o;
  o.release_height = 0.01;  // below contact_height
  EXPECT_THROW(clean_motion(m, o), Error);
  Motion bad = m;
  bad.joints.pop_back();
  EXPECT_THROW(clean_motion(bad), Error);
  EXPECT_THROW(parse_skeleton_source("joints"), Error);
  EXPECT_EQ(parse_skeleton_source("rotations"), SkeletonSource::kRotations);
}

}  // namespace
}  // namespace stmc
