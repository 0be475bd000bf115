#include "motion/time_reversal.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "motion/smplrifke.h"
#include "motion_test_util.h"
#include "stmc/error.h"

using namespace stmc;
namespace sr = motion::smplrifke;

namespace {
Motion turning_walk(int n) {
  const auto s = test::synth_motion(n, 7, [](int f) { return 0.02 * f; });
  Motion m;
  m.n_frames = s.n_frames;
  m.poses = s.poses;
  m.trans = s.trans;
  m.joints = s.joints;
  return m;
}

double mean_feature(const std::vector<double>& f, int n, int d) {
  double s = 0;
  for (int t = 0; t < n; ++t) s += f[static_cast<size_t>(t) * sr::kNumFeats + d];
  return s / n;
}
}  // namespace

TEST(TimeReversal, ReversesEveryArrayFrameByFrameAndTwiceIsIdentity) {
  const Motion m = turning_walk(25);
  const Motion r = motion::reverse_motion(m);
  ASSERT_EQ(r.n_frames, m.n_frames);
  EXPECT_EQ(r.fps, m.fps);
  for (int t = 0; t < m.n_frames; ++t) {
    const int u = m.n_frames - 1 - t;
    for (int k = 0; k < kNumBodyJoints * 3; ++k)
      ASSERT_EQ(r.poses[t * kNumBodyJoints * 3 + k], m.poses[u * kNumBodyJoints * 3 + k]) << t;
    for (int k = 0; k < 3; ++k) ASSERT_EQ(r.trans[t * 3 + k], m.trans[u * 3 + k]) << t;
    for (int k = 0; k < kNumJoints * 3; ++k)
      ASSERT_EQ(r.joints[t * kNumJoints * 3 + k], m.joints[u * kNumJoints * 3 + k]) << t;
  }
  const Motion twice = motion::reverse_motion(r);
  EXPECT_EQ(twice.poses, m.poses);
  EXPECT_EQ(twice.trans, m.trans);
  EXPECT_EQ(twice.joints, m.joints);
}

// The synthetic figure walks forward (-Y in its own frame, ~1 m/s) while turning left. Played
// backwards it walks backwards (+Y) and turns right, at the same speed and rate.
TEST(TimeReversal, AForwardWalkBecomesABackwardWalkTurningTheOtherWay) {
  const int n = 60;
  const Motion m = turning_walk(n);
  const auto f = sr::encode(m), fr = sr::encode(motion::reverse_motion(m));
  const double fwd = mean_feature(f, n - 1, sr::kVelXY + 1);
  const double rev = mean_feature(fr, n - 1, sr::kVelXY + 1);
  const double turn = mean_feature(f, n - 1, sr::kVelHeading);
  const double rturn = mean_feature(fr, n - 1, sr::kVelHeading);
  EXPECT_LT(fwd, -0.02);  // metres per frame, forward is -y
  EXPECT_NEAR(rev, -fwd, 0.1 * std::abs(fwd));
  EXPECT_NEAR(turn, 0.02, 0.002);
  EXPECT_NEAR(rturn, -turn, 0.002);
}

TEST(TimeReversal, RejectsAMotionWhoseArraysDoNotMatchItsFrames) {
  Motion m = turning_walk(10);
  m.trans.pop_back();
  try {
    motion::reverse_motion(m);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("trans"), std::string::npos) << e.what();
  }
}

TEST(TimeReversal, HoldEndsRepeatsTheEdgeFramesAndTheClipStandsStillThere) {
  const Motion m = turning_walk(25);
  const Motion h = motion::hold_ends(m, 4, 7);
  ASSERT_EQ(h.n_frames, 36);
  EXPECT_EQ(h.fps, m.fps);
  for (int t = 0; t < h.n_frames; ++t) {
    const int u = std::clamp(t - 4, 0, m.n_frames - 1);
    for (int k = 0; k < kNumBodyJoints * 3; ++k)
      ASSERT_EQ(h.poses[t * kNumBodyJoints * 3 + k], m.poses[u * kNumBodyJoints * 3 + k]) << t;
    for (int k = 0; k < 3; ++k) ASSERT_EQ(h.trans[t * 3 + k], m.trans[u * 3 + k]) << t;
    for (int k = 0; k < kNumJoints * 3; ++k)
      ASSERT_EQ(h.joints[t * kNumJoints * 3 + k], m.joints[u * kNumJoints * 3 + k]) << t;
  }
  EXPECT_EQ(motion::mean_joint_speed(h, 0, 1), 0.0);
  EXPECT_EQ(motion::mean_joint_speed(h, 34, 35), 0.0);
  // The walk moves about 1 m/s: its edge frames are not at rest.
  EXPECT_GT(motion::mean_joint_speed(m, 0, 1), 0.5);
  const Motion same = motion::hold_ends(m, 0, 0);
  EXPECT_EQ(same.joints, m.joints);
  EXPECT_THROW(motion::hold_ends(m, -1, 0), Error);
  EXPECT_THROW(motion::mean_joint_speed(m, 24, 25), Error);
}
