#include "motion/mirroring.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "motion/kinematics.h"
#include "motion/skeleton.h"
#include "motion_test_util.h"
#include "stmc/error.h"

using namespace stmc;
using test::max_abs_diff;

namespace {
std::string swap_side(std::string_view n) {
  std::string s(n);
  if (s.rfind("left_", 0) == 0) return "right_" + s.substr(5);
  if (s.rfind("right_", 0) == 0) return "left_" + s.substr(6);
  return s;
}
}  // namespace

// The PARE permutation swaps exactly the left/right joint names and is an involution that
// respects the tree (a mirrored joint's parent is the mirrored parent).
TEST(Mirroring, FlipPermutationSwapsLeftAndRight) {
  for (int j = 0; j < kNumJoints; ++j) {
    const int m = motion::kSmplFlipPerm[j];
    EXPECT_EQ(std::string(motion::kSmplJointNames[m]), swap_side(motion::kSmplJointNames[j])) << j;
    EXPECT_EQ(motion::kSmplFlipPerm[m], j);
    const int parent = motion::kSmplParents[j];
    EXPECT_EQ(motion::kSmplParents[m], parent < 0 ? -1 : motion::kSmplFlipPerm[parent]) << j;
  }
}

TEST(Mirroring, TwiceIsIdentity) {
  const auto s = test::synth_motion(30, 21, [](int f) { return 0.3 + 0.1 * f; });
  Motion m;
  m.n_frames = s.n_frames;
  m.poses = s.poses;
  m.trans = s.trans;
  m.joints = s.joints;
  const Motion once = motion::mirror_motion(m);
  EXPECT_NE(once.poses, m.poses);
  const Motion twice = motion::mirror_motion(once);
  EXPECT_EQ(twice.poses, m.poses);
  EXPECT_EQ(twice.trans, m.trans);
  EXPECT_EQ(twice.joints, m.joints);
  EXPECT_EQ(twice.fps, m.fps);
}

// FK commutes with mirroring when the rest skeleton is symmetric: FK(mirror(poses),
// mirror(trans)) = mirror(FK(poses, trans)). Checked with our skeleton and with the golden
// repr rest skeleton made symmetric.
TEST(Mirroring, CommutesWithForwardKinematics) {
  const auto rest = test::symmetric_rest_skeleton();
  double err = 0;
  int n = 0;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const int t = 20 + 7 * static_cast<int>(seed);
    const auto s = test::synth_motion(
        t, seed, [&](int f) { return -2.0 + 0.2 * seed * f; }, rest);
    const auto fk_mirrored = motion::forward_kinematics(motion::mirror_poses(s.poses, t),
                                                        motion::mirror_trans(s.trans, t), rest, t);
    err = std::max(err, max_abs_diff(fk_mirrored, motion::mirror_joints(s.joints, t)));
    ++n;
  }
  EXPECT_LE(err, 1e-12);
  std::printf("[ props   ] %d mirrored motions: |FK(mirror) - mirror(FK)| max %.3g m\n", n, err);

  // The skeleton really is symmetric and the test is sensitive: an asymmetric skeleton fails.
  auto skewed = rest;
  skewed[16 * 3 + 2] += 0.05;  // raise the left shoulder only
  const auto s = test::synth_motion(
      20, 1, [](int f) { return 0.1 * f; }, skewed);
  const auto fk_m = motion::forward_kinematics(motion::mirror_poses(s.poses, 20),
                                               motion::mirror_trans(s.trans, 20), skewed, 20);
  EXPECT_GT(max_abs_diff(fk_m, motion::mirror_joints(s.joints, 20)), 1e-3);
}

TEST(Mirroring, RejectsBadSizes) {
  EXPECT_THROW(motion::mirror_poses(std::vector<double>(65), 1), Error);
  EXPECT_THROW(motion::mirror_trans(std::vector<double>(6), 1), Error);
  EXPECT_THROW(motion::mirror_joints(std::vector<double>(72), 0), Error);
  Motion bad;
  bad.n_frames = 2;
  EXPECT_THROW(motion::mirror_motion(bad), Error);
}
