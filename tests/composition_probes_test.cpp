// The composition probe suite (issue 18): its timelines, its checks on procedural motions with
// known answers, and the held-arm counts.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "motion/mirroring.h"
#include "motion/synthetic_motion.h"
#include "probe/composition_probes.h"
#include "stmc/timeline.h"

namespace stmc::probe {
namespace {

TEST(CompositionProbes, EveryArmActionOverEveryLegActionInBothModes) {
  const auto& suite = composition_suite();
  std::map<std::string, const CompositionProbe*> by;
  std::map<std::pair<int, int>, int> spatial;  // (mode, side) -> count
  int temporal = 0;
  for (const auto& p : suite) {
    const std::vector<Timeline> tl = parse_timelines(p.spec.timeline, p.spec.name);
    ASSERT_EQ(tl.size(), 1u);
    EXPECT_TRUE(by.emplace(p.spec.name, &p).second) << "duplicate " << p.spec.name;
    if (p.arm.empty()) {
      ++temporal;
      EXPECT_EQ(p.arm_checks, 0);
      continue;
    }
    ++spatial[{static_cast<int>(p.mode), static_cast<int>(p.side)}];
    // The arm prompt drives exactly the arm(s) its text names.
    const auto& arm = tl[0].intervals.at(1);
    const bool left = has_body_part(arm.bodyparts, BodyPart::kLeftArm);
    const bool right = has_body_part(arm.bodyparts, BodyPart::kRightArm);
    EXPECT_EQ(left, p.side != ArmSide::kRight) << p.spec.name;
    EXPECT_EQ(right, p.side != ArmSide::kLeft) << p.spec.name;
    EXPECT_EQ(arm.text.find(p.side == ArmSide::kLeft ? "right" : "left"), std::string::npos)
        << p.spec.name;
  }
  for (const GenerationMode mode : {GenerationMode::kStmc, GenerationMode::kSinc})
    for (const ArmSide side : {ArmSide::kLeft, ArmSide::kRight, ArmSide::kBoth})
      EXPECT_EQ((spatial[{static_cast<int>(mode), static_cast<int>(side)}]), 10)
          << "5 leg actions x {raise, wave}";
  EXPECT_EQ(temporal, 24) << "12 ordered pairs in each mode";
}

TEST(CompositionProbes, ChecksOnProceduralMotions) {
  const auto& suite = composition_suite();
  std::map<std::string, const CompositionProbe*> by;
  for (const auto& p : suite) by[p.spec.name] = &p;
  const auto get = [&](const std::string& name) -> const CompositionProbe& { return *by.at(name); };
  // The demo wave: stands and waves the right hand above the head for the whole 8 s.
  const Motion wave = motion::make_synthetic_motion("wave", 160);
  const Motion wave_left = motion::mirror_motion(wave);
  const Motion walk = motion::make_synthetic_motion("walk", 160);
  const CompositionProbe& right_stand = get("wave with the right hand while stand still (STMC)");
  const CompositionProbe& left_stand = get("wave with the left hand while stand still (SINC)");
  EXPECT_TRUE(judge_samples(right_stand.spec, {wave}).pass);
  EXPECT_TRUE(arm_action_held(right_stand, {wave}));
  EXPECT_FALSE(arm_action_held(left_stand, {wave}));
  EXPECT_TRUE(arm_action_held(left_stand, {wave_left}));
  EXPECT_TRUE(arm_action_held(get("raise the right arm while walk forwards (STMC)"), {wave}));
  EXPECT_FALSE(arm_action_held(get("raise both arms in the air while stand still (STMC)"), {wave}));
  // The arm held but the legs did not walk: the probe fails while the arm counts as held.
  const CompositionProbe& wave_walk = get("wave with the right hand while walk forwards (STMC)");
  EXPECT_TRUE(arm_action_held(wave_walk, {wave}));
  EXPECT_FALSE(judge_samples(wave_walk.spec, {wave}).pass);
  // The demo walk swings its arms below the shoulders and walks: legs pass, arm fails.
  EXPECT_FALSE(arm_action_held(wave_walk, {walk}));
  const std::vector<ProbeCheck> c = wave_walk.spec.judge(walk);
  ASSERT_EQ(c.size(), 3u);
  EXPECT_TRUE(c.back().pass) << c.back().measure << " " << c.back().value;
  // Majority over samples.
  EXPECT_TRUE(arm_action_held(right_stand, {wave, wave, walk}));
  EXPECT_FALSE(arm_action_held(right_stand, {wave, walk, walk}));
  // The counts per mode and side.
  std::vector<CompositionProbe> probes = {right_stand, left_stand,
                                          get("wave with the left hand while stand still (STMC)")};
  const std::vector<HeldCount> held = count_held(probes, {{wave}, {wave_left}, {wave}});
  ASSERT_EQ(held.size(), 3u);
  std::map<std::pair<int, int>, std::pair<int, int>> got;
  for (const auto& h : held)
    got[{static_cast<int>(h.mode), static_cast<int>(h.side)}] = {h.held, h.total};
  EXPECT_EQ((got[{static_cast<int>(GenerationMode::kStmc), static_cast<int>(ArmSide::kRight)}]),
            std::make_pair(1, 1));
  EXPECT_EQ((got[{static_cast<int>(GenerationMode::kStmc), static_cast<int>(ArmSide::kLeft)}]),
            std::make_pair(0, 1));
  EXPECT_EQ((got[{static_cast<int>(GenerationMode::kSinc), static_cast<int>(ArmSide::kLeft)}]),
            std::make_pair(1, 1));
}

TEST(CompositionProbes, TemporalPairsJudgeEachHalf) {
  const CompositionProbe* p = nullptr;
  for (const auto& c : composition_suite())
    if (c.spec.name == "walk forwards then stand still (STMC)") p = &c;
  ASSERT_NE(p, nullptr);
  const Motion walk = motion::make_synthetic_motion("walk", 200);
  const std::vector<ProbeCheck> c = p->spec.judge(walk);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_TRUE(c[0].pass) << "it walks in the first half";
  EXPECT_FALSE(c[1].pass) << "and does not stand still in the second";
}

}  // namespace
}  // namespace stmc::probe
