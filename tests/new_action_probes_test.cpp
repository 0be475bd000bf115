// The issue-26 probe measures (kick, punch, clap, sit down, jumping jacks, pick up, throw, point,
// jump with 10 cm clearance) on synthetic joint tracks that pass and that fail.
#include <gtest/gtest.h>

#include <functional>

#include "motion/rest_pose.h"
#include "probe/motion_measures.h"
#include "probe/probe_suite.h"

using namespace stmc;
using namespace stmc::probe;

namespace {

// A person standing with the arms down (SMPL rest proportions, feet on the floor, facing -Y),
// `n` frames at 20 fps; `edit(frame, joints)` moves joints of a frame ([24][3], Z-up).
using Edit = std::function<void(int, double*)>;
Motion track(int n, const Edit& edit = nullptr) {
  const auto rest = motion::rest_joints_from_lengths(motion::default_bone_lengths());
  double lowest = 1e9;
  for (int j = 0; j < kNumJoints; ++j) lowest = std::min(lowest, rest[3 * j + 2]);
  Motion m;
  m.fps = 20;
  m.n_frames = n;
  m.joints.resize(static_cast<size_t>(n) * kNumJoints * 3);
  for (int k = 0; k < n; ++k) {
    double* q = &m.joints[static_cast<size_t>(k) * kNumJoints * 3];
    for (int j = 0; j < kNumJoints; ++j)
      for (int c = 0; c < 3; ++c) q[3 * j + c] = rest[3 * j + c] - (c == 2 ? lowest : 0.0);
    for (int side = 0; side < 2; ++side) {  // arms down
      const int sh = side ? kRightShoulder : kLeftShoulder;
      const int el = side ? kRightElbow : kLeftElbow, wr = side ? kRightWrist : kLeftWrist;
      for (int c = 0; c < 2; ++c) q[3 * el + c] = q[3 * wr + c] = q[3 * sh + c];
      q[3 * el + 2] = q[3 * sh + 2] - 0.26;
      q[3 * wr + 2] = q[3 * sh + 2] - 0.50;
    }
    if (edit) edit(k, q);
  }
  return m;
}

void set(double* q, int j, double x, double y, double z) {
  q[3 * j] = x;
  q[3 * j + 1] = y;
  q[3 * j + 2] = z;
}
void shift_all(double* q, double dz) {
  for (int j = 0; j < kNumJoints; ++j) q[3 * j + 2] += dz;
}

bool passes(const std::string& action, const Motion& m) {
  const ProbeSpec* s = new_action_probe(action);
  EXPECT_NE(s, nullptr) << action;
  return s && judge_samples(*s, {m}).pass;
}

}  // namespace

TEST(NewActionProbes, InTheSuiteAndMarked) {
  int n = 0;
  for (const auto& s : probe_suite()) n += s.new_action;
  EXPECT_EQ(n, 9);
  for (const char* a : {"jump", "kick", "punch", "clap", "sit_down", "jumping_jacks", "pick_up",
                        "throw", "point"}) {
    const ProbeSpec* s = new_action_probe(a);
    ASSERT_NE(s, nullptr) << a;
    EXPECT_TRUE(s->new_action);
    EXPECT_TRUE(judge_samples(*s, {track(60)}).new_action);
    EXPECT_FALSE(passes(a, track(60))) << a << ": standing still must fail";
  }
  EXPECT_EQ(new_action_probe("walk"), nullptr);
}

TEST(NewActionProbes, JumpNeedsBothFeetTenCentimetresUp) {
  auto jump = [](double h) {
    return track(60, [h](int k, double* q) {
      if (k >= 30 && k < 34) shift_all(q, h);
    });
  };
  EXPECT_TRUE(passes("jump", jump(0.15)));
  EXPECT_FALSE(passes("jump", jump(0.06)));
  // One foot up is not a jump.
  EXPECT_FALSE(passes("jump", track(60, [](int k, double* q) {
                        if (k >= 30) q[3 * kLeftAnkle + 2] += 0.3, q[3 * kLeftFoot + 2] += 0.3;
                      })));
}

TEST(NewActionProbes, KickFootAboveTheOtherKnee) {
  auto kick = [](double above) {
    return track(60, [above](int k, double* q) {
      if (k < 25 || k > 35) return;
      const double knee = q[3 * kLeftKnee + 2];
      q[3 * kRightAnkle + 2] = knee + above;
      q[3 * kRightFoot + 2] = knee + above;
      q[3 * kRightAnkle + 1] = q[3 * kRightFoot + 1] = -0.6;  // in front
    });
  };
  EXPECT_TRUE(passes("kick", kick(0.1)));
  EXPECT_FALSE(passes("kick", kick(-0.1)));
}

TEST(NewActionProbes, PunchReachesFortyCentimetresAndComesBack) {
  auto punch = [](double reach, bool back) {
    return track(60, [=](int k, double* q) {
      const double* sh = &q[3 * kRightShoulder];
      double a = k < 20   ? 0
                 : k < 30 ? (k - 20) / 10.0
                          : (back ? std::max(0.0, 1 - (k - 30) / 10.0) : 1);
      set(q, kRightWrist, sh[0], sh[1] - a * reach, sh[2] - (1 - a) * 0.5);
    });
  };
  EXPECT_TRUE(passes("punch", punch(0.5, true)));
  EXPECT_FALSE(passes("punch", punch(0.3, true)));   // not far enough
  EXPECT_FALSE(passes("punch", punch(0.5, false)));  // stays out: a reach, not a punch
}

TEST(NewActionProbes, ClapThreeMeetings) {
  auto clap = [](int times) {
    return track(80, [times](int k, double* q) {
      const int cycle = k / 20;
      const bool together = cycle < times && k % 20 >= 8 && k % 20 < 12;
      const double x = together ? 0.03 : 0.25;
      set(q, kLeftWrist, x, -0.3, 1.2);
      set(q, kRightWrist, -x, -0.3, 1.2);
    });
  };
  EXPECT_TRUE(passes("clap", clap(3)));
  EXPECT_FALSE(passes("clap", clap(2)));
}

TEST(NewActionProbes, SitDownDropsAndStays) {
  auto sit = [](double drop, bool stay) {
    return track(100, [=](int k, double* q) {
      double a = k < 20 ? 0 : k < 40 ? (k - 20) / 20.0 : 1;
      if (!stay && k >= 70) a = std::max(0.0, 1 - (k - 70) / 10.0);
      for (int j = 0; j < kNumJoints; ++j)
        if (j != kLeftAnkle && j != kRightAnkle && j != kLeftFoot && j != kRightFoot)
          q[3 * j + 2] -= a * drop;
    });
  };
  EXPECT_TRUE(passes("sit_down", sit(0.4, true)));
  EXPECT_FALSE(passes("sit_down", sit(0.2, true)));   // a crouch
  EXPECT_FALSE(passes("sit_down", sit(0.4, false)));  // sits and stands up again
}

TEST(NewActionProbes, JumpingJacksThreeCycles) {
  auto jacks = [](int cycles, double feet) {
    return track(100, [=](int k, double* q) {
      const bool open = k / 20 < cycles && k % 20 < 10;
      if (!open) return;
      const double head = q[3 * kHead + 2];
      q[3 * kLeftWrist + 2] = q[3 * kRightWrist + 2] = head + 0.2;
      q[3 * kLeftAnkle] += feet / 2;
      q[3 * kRightAnkle] -= feet / 2;
    });
  };
  EXPECT_TRUE(passes("jumping_jacks", jacks(3, 0.5)));
  EXPECT_FALSE(passes("jumping_jacks", jacks(2, 0.5)));
  EXPECT_FALSE(passes("jumping_jacks", jacks(4, 0.0)));  // arms only: feet stay together
}

TEST(NewActionProbes, PickUpWristBelowKnee) {
  auto pick = [](double wrist_z) {
    return track(60, [=](int k, double* q) {
      if (k >= 20 && k < 40) q[3 * kRightWrist + 2] = wrist_z;
    });
  };
  EXPECT_TRUE(passes("pick_up", pick(0.2)));
  EXPECT_FALSE(passes("pick_up", pick(0.7)));
}

TEST(NewActionProbes, ThrowWindUpThenFastForward) {
  auto thr = [](double speed, bool wind_up) {
    return track(60, [=](int k, double* q) {
      const double* sh = &q[3 * kRightShoulder];
      if (k >= 20 && k < 30)
        set(q, kRightWrist, sh[0], sh[1] + 0.2, sh[2] + (wind_up ? 0.2 : -0.3));
      if (k >= 30 && k < 36)
        set(q, kRightWrist, sh[0], sh[1] + 0.2 - (k - 29) * speed / 20,
            sh[2] + (wind_up ? 0.1 : -0.3));
    });
  };
  EXPECT_TRUE(passes("throw", thr(3.0, true)));
  EXPECT_FALSE(passes("throw", thr(1.0, true)));   // too slow
  EXPECT_FALSE(passes("throw", thr(3.0, false)));  // no wind-up
}

TEST(NewActionProbes, PointArmStretchedAtShoulderHeight) {
  auto point = [](int frames, double dz) {
    return track(60, [=](int k, double* q) {
      if (k < 20 || k >= 20 + frames) return;
      const double* sh = &q[3 * kRightShoulder];
      const double l1 = 0.26, l2 = 0.24;
      set(q, kRightElbow, sh[0], sh[1] - l1, sh[2] + dz * l1 / (l1 + l2));
      set(q, kRightWrist, sh[0], sh[1] - (l1 + l2), sh[2] + dz);
    });
  };
  EXPECT_TRUE(passes("point", point(20, 0.0)));
  EXPECT_FALSE(passes("point", point(6, 0.0)));   // 0.3 s
  EXPECT_FALSE(passes("point", point(20, 0.5)));  // arm raised above the shoulder, not pointing
}
