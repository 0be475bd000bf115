// Motion probes (src/probe): the measures on procedural motions with known answers, and the
// suite's verdict logic.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "motion/mirroring.h"
#include "motion/synthetic_motion.h"
#include "probe/motion_measures.h"
#include "probe/probe_suite.h"
#include "stmc/timeline.h"

namespace stmc::probe {
namespace {

Motion reversed(const Motion& m) {
  Motion r = m;
  for (int k = 0; k < m.n_frames; ++k) {
    const int s = m.n_frames - 1 - k;
    std::copy_n(m.joints.begin() + s * kNumJoints * 3, kNumJoints * 3,
                r.joints.begin() + k * kNumJoints * 3);
    std::copy_n(m.trans.begin() + s * 3, 3, r.trans.begin() + k * 3);
    std::copy_n(m.poses.begin() + s * kNumBodyJoints * 3, kNumBodyJoints * 3,
                r.poses.begin() + k * kNumBodyJoints * 3);
  }
  return r;
}

// Every joint moved by f(frame) (a rigid translation per frame).
template <typename F>
Motion shifted(const Motion& m, F f) {
  Motion r = m;
  for (int k = 0; k < m.n_frames; ++k) {
    const V3 d = f(k);
    for (int j = 0; j < kNumJoints; ++j)
      for (int a = 0; a < 3; ++a) r.joints[(k * kNumJoints + j) * 3 + a] += d[a];
  }
  return r;
}

// Every joint turned about the vertical axis through the origin by f(frame) radians.
template <typename F>
Motion turned(const Motion& m, F f) {
  Motion r = m;
  for (int k = 0; k < m.n_frames; ++k) {
    const double a = f(k), c = std::cos(a), s = std::sin(a);
    for (int j = 0; j < kNumJoints; ++j) {
      double* p = &r.joints[(k * kNumJoints + j) * 3];
      const double x = p[0], y = p[1];
      p[0] = c * x - s * y;
      p[1] = s * x + c * y;
    }
  }
  return r;
}

// A still standing pose: the first frame of the wave demo repeated.
Motion still(int n) {
  Motion w = motion::make_synthetic_motion("wave", 1);
  Motion m = w;
  m.n_frames = n;
  m.joints.clear();
  m.poses.clear();
  m.trans.clear();
  for (int k = 0; k < n; ++k) {
    m.joints.insert(m.joints.end(), w.joints.begin(), w.joints.end());
    m.poses.insert(m.poses.end(), w.poses.begin(), w.poses.end());
    m.trans.insert(m.trans.end(), w.trans.begin(), w.trans.end());
  }
  return m;
}

TEST(MotionMeasures, SyntheticWalkGoesForwardAlternatesFeetAndTurnsLeft) {
  const Motion m = motion::make_synthetic_motion("walk", 200);
  const Range first = seconds(m, 0.0, 3.0);  // before the turn
  EXPECT_GT(forward_speed(m, first), 0.8);
  EXPECT_LT(forward_speed(m, first), 1.4);
  EXPECT_NEAR(horizontal_speed(m, first), 1.1, 0.25);
  EXPECT_GE(foot_alternations(m, whole(m)), 6);
  const double turn = heading_change_deg(m, whole(m));
  EXPECT_NEAR(turn, 90.0, 15.0) << "the demo turns left by 90 degrees";
  // Mirrored, the same walk turns right.
  EXPECT_NEAR(heading_change_deg(motion::mirror_motion(m), whole(m)), -turn, 1e-6);
  // Played backwards it walks backwards (and turns the other way).
  const Motion back = reversed(m);
  EXPECT_LT(forward_speed(back, first), -0.8);
  EXPECT_NEAR(heading_change_deg(back, whole(back)), -turn, 1e-6);
}

TEST(MotionMeasures, SyntheticWaveRaisesAndWavesTheRightHandOnly) {
  const Motion m = motion::make_synthetic_motion("wave", 120);
  const Range r = whole(m);
  EXPECT_GT(fraction_above(m, r, kRightWrist, kRightShoulder), 0.5);
  EXPECT_GE(lateral_reversals(m, r, kRightWrist, kRightShoulder), 3);
  EXPECT_EQ(fraction_above(m, r, kLeftWrist, kLeftShoulder), 0.0);
  EXPECT_LT(max_pelvis_excursion(m, r), 0.05);
  // Mirrored: the left hand waves.
  const Motion l = motion::mirror_motion(m);
  EXPECT_GT(fraction_above(l, r, kLeftWrist, kLeftShoulder), 0.5);
  EXPECT_GE(lateral_reversals(l, r, kLeftWrist, kLeftShoulder), 3);
  EXPECT_EQ(fraction_above(l, r, kRightWrist, kRightShoulder), 0.0);
  // A still pose has no reversals.
  EXPECT_EQ(lateral_reversals(still(60), whole(still(60)), kRightWrist, kRightShoulder), 0);
}

TEST(MotionMeasures, StillPoseIsIdleAndRealistic) {
  const Motion m = still(40);
  EXPECT_EQ(max_pelvis_excursion(m, whole(m)), 0.0);
  EXPECT_EQ(horizontal_speed(m, whole(m)), 0.0);
  EXPECT_EQ(forward_speed(m, whole(m)), 0.0);
  EXPECT_EQ(heading_change_deg(m, whole(m)), 0.0);
  EXPECT_EQ(foot_alternations(m, whole(m)), 0);
  EXPECT_NEAR(bone_length_drift(m), 0.0, 1e-12);
  EXPECT_EQ(airborne_frames(m, whole(m)), 0);
  int contact = 0;
  EXPECT_EQ(foot_skating(m, 0.05, &contact), 0.0);
  EXPECT_GT(contact, 0) << "the demo's feet touch the floor";
  EXPECT_EQ(floor_penetration(m).max_depth, std::max(0.0, -min_height(m, whole(m), kLeftFoot)));
}

TEST(MotionMeasures, SlidingSinkingJumpingAndStretchingAreMeasured) {
  const Motion m = still(40);
  // Sliding at 1 m/s along x with the feet on the floor: skating 1 m/s, forward speed ~0.
  const Motion slide = shifted(m, [](int k) { return V3{k / 20.0, 0, 0}; });
  EXPECT_NEAR(foot_skating(slide), 1.0, 1e-9);
  EXPECT_NEAR(horizontal_speed(slide, whole(slide)), 1.0, 1e-9);
  // Sunk 10 cm: the deepest foot is 10 cm below its original height.
  const double foot0 =
      std::min(min_height(m, whole(m), kLeftFoot), min_height(m, whole(m), kRightFoot));
  const double ankle0 =
      std::min(min_height(m, whole(m), kLeftAnkle), min_height(m, whole(m), kRightAnkle));
  const Motion sunk = shifted(m, [](int) { return V3{0, 0, -0.10}; });
  const Penetration p = floor_penetration(sunk);
  EXPECT_NEAR(p.max_depth, 0.10 - std::min(foot0, ankle0), 1e-9);
  EXPECT_EQ(p.fraction, 1.0);
  // A 20 cm jump over frames 10..14.
  const Motion jump = shifted(m, [](int k) { return V3{0, 0, k >= 10 && k < 15 ? 0.2 : 0.0}; });
  EXPECT_EQ(airborne_frames(jump, whole(jump)), 5);
  EXPECT_NEAR(pelvis_rise(jump, whole(jump)), 0.2, 1e-9);
  // The head drops 30 cm and comes back: a bow.
  Motion bow = m;
  for (int k = 10; k < 20; ++k) bow.joints[(k * kNumJoints + kHead) * 3 + 2] -= 0.3;
  const DropReturn d = drop_and_return(bow, whole(bow), kHead);
  EXPECT_NEAR(d.drop, 0.3, 1e-9);
  EXPECT_NEAR(d.final_drop, 0.0, 1e-9);
  // One leaf bone (neck -> head) alternately 10% longer and shorter: its std/mean is 0.1, the
  // other 20 bones are constant, so the mean over the 21 bones is 0.1 / 21.
  Motion stretch = m;
  for (int k = 0; k < m.n_frames; ++k) {
    const double s = k % 2 ? 1.1 : 0.9;
    for (int a = 0; a < 3; ++a) {
      const double p0 = m.joints[(k * kNumJoints + kNeck) * 3 + a];
      const double h = m.joints[(k * kNumJoints + kHead) * 3 + a];
      stretch.joints[(k * kNumJoints + kHead) * 3 + a] = p0 + s * (h - p0);
    }
  }
  EXPECT_NEAR(bone_length_drift(stretch), 0.1 / 21, 1e-6);
}

TEST(ProbeSuite, TimelinesParseAndDemosPassTheirProbes) {
  std::map<std::string, const ProbeSpec*> by;
  for (const auto& s : probe_suite()) {
    EXPECT_NO_THROW(parse_timelines(s.timeline, s.name)) << s.name;
    by[s.name] = &s;
  }
  EXPECT_GE(by.size(), 17u);
  const Motion walk = motion::make_synthetic_motion("walk", 120);
  const Motion wave = motion::make_synthetic_motion("wave", 120);
  const auto verdict = [&](const std::string& probe, const Motion& m) {
    return judge_samples(*by.at(probe), {m}).pass;
  };
  EXPECT_TRUE(verdict("walk forward", walk));
  EXPECT_FALSE(verdict("walk backwards", walk));
  EXPECT_TRUE(verdict("walk backwards", reversed(walk)));
  EXPECT_FALSE(verdict("walk forward", wave));
  EXPECT_TRUE(verdict("wave right hand", wave));
  EXPECT_FALSE(verdict("wave left hand", wave));
  EXPECT_TRUE(verdict("wave left hand", motion::mirror_motion(wave)));
  EXPECT_TRUE(verdict("raise the right hand", wave));
  EXPECT_FALSE(verdict("raise both hands", wave));
  EXPECT_TRUE(verdict("stand idle", wave));
  EXPECT_FALSE(verdict("stand idle", walk));
  EXPECT_TRUE(verdict("turn left", walk));
  EXPECT_FALSE(verdict("turn right", walk));
  // A turn, not a spin: standing still while turning 2 full revolutions left fails turn left.
  const Motion spin = turned(still(120), [](int k) { return 4.0 * M_PI * k / 119.0; });
  EXPECT_NEAR(heading_change_deg(spin, whole(spin)), 720.0, 1.0);
  EXPECT_FALSE(verdict("turn left", spin));
  EXPECT_TRUE(verdict("turn left", turned(still(120), [](int k) { return M_PI * k / 119.0; })));
  EXPECT_TRUE(verdict("turn right", turned(still(120), [](int k) { return -M_PI * k / 119.0; })));
  EXPECT_FALSE(verdict("jump", walk));
}

TEST(ProbeSuite, MajorityOfSamplesDecides) {
  const Motion walk = motion::make_synthetic_motion("walk", 120);
  const Motion wave = motion::make_synthetic_motion("wave", 120);
  const ProbeSpec* spec = &probe_suite().front();
  ASSERT_EQ(spec->name, "walk forward");
  const ProbeResult two_of_three = judge_samples(*spec, {walk, walk, wave});
  EXPECT_TRUE(two_of_three.pass);
  EXPECT_EQ(two_of_three.samples_passed, 2);
  const ProbeResult one_of_three = judge_samples(*spec, {walk, wave, wave});
  EXPECT_FALSE(one_of_three.pass);
  EXPECT_EQ(one_of_three.median_checks.front().samples_passed, 1);
  const ProbeResult half = judge_samples(*spec, {walk, wave});
  EXPECT_FALSE(half.pass) << "a tie is not a majority";
  // Realism over all motions: the standing wave is clean; the procedural walk moves its pelvis
  // at a constant speed while the legs swing, so its supporting foot slides (~1.5 m/s) and the
  // skating check catches it.
  const ProbeResult real = judge_realism({{"a", {wave, wave, walk}}});
  EXPECT_EQ(real.samples, 3);
  EXPECT_TRUE(real.pass);
  ASSERT_EQ(real.median_checks.front().measure, "foot skating in contact (m/s)");
  EXPECT_EQ(real.median_checks.front().samples_passed, 2);
  EXPECT_GT(foot_skating(walk), 1.0);
  EXPECT_FALSE(judge_realism({{"a", {walk}}}).pass);
  // Relations: a "run" that is the walk itself is not faster than the walk.
  const auto rel = judge_relations({{"walk forward", {walk}}, {"run", {walk}}});
  ASSERT_EQ(rel.size(), 1u);
  EXPECT_FALSE(rel[0].pass);
  EXPECT_NEAR(rel[0].median_checks[0].value, 1.0, 1e-12);
}

}  // namespace
}  // namespace stmc::probe
