// Long texts (PlanOptions::max_text_frames, issue 21 item 2): a text interval longer than the
// limit is denoised as consecutive pieces of the same text whose extended crops overlap by l
// frames, stitched at each cut by an unconditional transition crop (DiffCollage), so every
// crop fits the model; timelines without long texts keep exactly the reference's plan.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "plan_test_util.h"
#include "stmc/error.h"
#include "stmc/plan_builder.h"
#include "stmc/timeline.h"
#include "test_support.h"

namespace stmc {
namespace {

Plan plan_of(const std::string& text, int max_text_frames, bool sinc = false,
             double overlap_s = 0.5) {
  const std::vector<Timeline> tls = parse_timelines(text, "long.txt");
  EXPECT_EQ(tls.size(), 1u);
  PlanOptions opt = sinc ? PlanOptions::sinc(overlap_s) : PlanOptions::stmc(overlap_s);
  opt.max_text_frames = max_text_frames;
  LowestIndexTieBreaker ties;
  return build_plan(tls.at(0), opt, ties);
}

// The text crops (all_intervals before the transitions) and their texts.
int n_text_crops(const Plan& p) {
  return static_cast<int>(p.all_intervals.size()) - p.n_uncond;
}

TEST(PlanLongText, LongIntervalIsCutIntoOverlappingPiecesOfTheSameText) {
  // 60 s = 1200 frames at l = 10, pieces of at most 200 frames: six pieces of 200.
  const Plan p = plan_of("walk forward # 0.0 # 60.0 # legs\n", 200);
  ASSERT_EQ(p.max_t, 1200);
  ASSERT_EQ(p.original.size(), 6u);
  ASSERT_EQ(n_text_crops(p), 6);
  EXPECT_EQ(p.max_text_frames, 200);
  EXPECT_EQ(p.text_source, std::vector<int>(6, 0));
  for (size_t k = 0; k < p.original.size(); ++k) {
    SCOPED_TRACE(k);
    EXPECT_EQ(p.original[k].text, "walk forward");
    EXPECT_EQ(p.texts[k], "walk forward");
    EXPECT_LE(p.original[k].end - p.original[k].start, 200);
    // Each crop is its piece extended by l/2 and l - l/2: at most max_text_frames + l.
    EXPECT_LE(p.lengths[k], 200 + p.overlap_frames);
    if (k > 0) {
      EXPECT_EQ(p.original[k].start, p.original[k - 1].end);  // consecutive, no gap
      // Neighbouring crops overlap by exactly l frames around the cut.
      EXPECT_EQ(p.all_intervals[k - 1].end - p.all_intervals[k].start, p.overlap_frames);
    }
  }
  // The pieces cover the interval, the crops cover every frame.
  EXPECT_EQ(p.original.front().start, 0);
  EXPECT_EQ(p.original.back().end, 1200);
  // One unconditional transition crop ("") over each of the 5 cuts, subtracted (DiffCollage).
  ASSERT_EQ(p.n_uncond, 5);
  ASSERT_EQ(p.trans_intervals.size(), 5u);
  for (int k = 0; k < 5; ++k) {
    const int cut = p.original[static_cast<size_t>(k) + 1].start;
    EXPECT_EQ(p.trans_intervals[static_cast<size_t>(k)],
              (FrameSpan{cut - p.overlap_left, cut + p.overlap_right}));
    EXPECT_EQ(p.texts[static_cast<size_t>(6 + k)], "");
  }
  for (int bp = 0; bp < kNumBodyParts; ++bp) EXPECT_EQ(p.bp_trans_info[bp].size(), 5u);
  EXPECT_TRUE(test::net_weight_one(p));
}

TEST(PlanLongText, SixHundredSecondsHasLinearlyManyBoundedCrops) {
  const Plan p = plan_of(
      "walk in a circle # 0.0 # 600.0 # legs\nwave the right hand # 100.0 # 400.0 # right arm\n",
      200);
  ASSERT_EQ(p.max_t, 12000);
  // 60 pieces of the walk, 30 of the wave.
  EXPECT_EQ(std::count(p.text_source.begin(), p.text_source.end(), 0), 60);
  EXPECT_EQ(std::count(p.text_source.begin(), p.text_source.end(), 1), 30);
  EXPECT_EQ(*std::max_element(p.lengths.begin(), p.lengths.end()), 200 + p.overlap_frames);
  for (size_t k = 0; k < p.original.size(); ++k) {
    EXPECT_EQ(p.original[k].text,
              p.text_source[k] == 0 ? "walk in a circle" : "wave the right hand");
  }
  EXPECT_TRUE(test::net_weight_one(p));
}

TEST(PlanLongText, ShortTimelinesKeepTheReferencePlanExactly) {
  // The golden example timelines and every MTT-sized text are shorter than 10 s.
  for (const char* name : {"timelines/walking_forward_wave_right_arm.txt",
                           "timelines/walking_circle_raising_arms.txt"}) {
    SCOPED_TRACE(name);
    const std::vector<Timeline> tls = read_timelines_file(test::golden_path(name));
    for (const Timeline& tl : tls) {
      PlanOptions cut = PlanOptions::stmc(0.5);
      cut.max_text_frames = 200;
      LowestIndexTieBreaker t1, t2;
      const Plan a = build_plan(tl, PlanOptions::stmc(0.5), t1);
      const Plan b = build_plan(tl, cut, t2);
      EXPECT_TRUE(b.text_source.empty());
      EXPECT_EQ(test::core_plan_json(a), test::core_plan_json(b));
    }
  }
  // A text of exactly the limit is not cut.
  const Plan p = plan_of("walk # 0.0 # 10.0 # legs\n", 200);
  EXPECT_EQ(p.original.size(), 1u);
  EXPECT_TRUE(p.text_source.empty());
}

TEST(PlanLongText, CutWhereTheTextDrivesNoBodyPartNeedsNoTransition) {
  // The wave of 0-30 s is cut at 10 s (frame 200), where "raise" holds the right arm: nothing
  // changes there, so there is no transition at 200; the walk (35 s) is cut elsewhere.
  const Plan p = plan_of(
      "walk # 0.0 # 35.0 # legs\nwave # 0.0 # 30.0 # right arm\n"
      "raise the right arm # 9.0 # 11.0 # right arm\n",
      200);
  ASSERT_EQ(std::count(p.text_source.begin(), p.text_source.end(), 1), 3);
  for (const FrameSpan& s : p.trans_intervals) {
    EXPECT_FALSE(s.start <= 200 && 200 < s.end) << s.start << ".." << s.end;
  }
  EXPECT_TRUE(test::net_weight_one(p));
}

TEST(PlanLongText, SincCutsWithoutOverlapAndLerpsAtTheCuts) {
  const Plan p = plan_of("walk forward # 0.0 # 25.0 # legs\n", 200, /*sinc=*/true);
  ASSERT_EQ(p.original.size(), 3u);  // 500 frames: 166, 167, 167
  EXPECT_EQ(p.n_uncond, 0);
  EXPECT_TRUE(p.trans_intervals.empty());
  for (size_t k = 0; k < 3; ++k) EXPECT_EQ(p.all_intervals[k].length(), p.lengths[k]);
  EXPECT_EQ(p.all_intervals[0].end, p.all_intervals[1].start);  // hard cuts
  for (int bp = 0; bp < kNumBodyParts; ++bp) EXPECT_EQ(p.bp_trans_info_lerp[bp].size(), 2u);
  EXPECT_TRUE(test::net_weight_one(p));
}

TEST(PlanLongText, PlanJsonShowsThePiecesAndReadsThemBack) {
  const Plan p = plan_of("walk forward # 0.0 # 25.0 # legs\n", 200);
  const auto j = timeline::plan_to_json(p);
  ASSERT_TRUE(j.contains("text_source"));
  EXPECT_EQ(j["max_text_frames"], 200);
  const Plan back = timeline::plan_from_json(nlohmann::json::parse(j.dump()));
  EXPECT_EQ(back.text_source, p.text_source);
  EXPECT_EQ(back.max_text_frames, 200);
  // A short plan's JSON has no such keys (the golden schema).
  EXPECT_FALSE(
      timeline::plan_to_json(plan_of("walk # 0.0 # 5.0 # legs\n", 200)).contains("text_source"));
}

TEST(PlanLongText, LimitFromTheModelsTableAndTrainingLength) {
  EXPECT_EQ(max_text_frames(20.0, 10), 200);         // 10 s, any table
  EXPECT_EQ(max_text_frames(20.0, 10, 485), 200);    // the shipped model: 512 - 27 tokens
  EXPECT_EQ(max_text_frames(20.0, 10, 100), 90);     // a small table: the overlap must fit
  EXPECT_EQ(max_text_frames(20.0, 10, 0, 3.0), 60);  // another training length
  EXPECT_EQ(test::error_code_of([] { max_text_frames(20.0, 10, 10); }), ErrorCode::kInvalidInput);
  EXPECT_EQ(test::error_code_of([] { max_text_frames(20.0, 10, 0, -1.0); }),
            ErrorCode::kInvalidInput);
  EXPECT_EQ(test::error_code_of([] { plan_of("walk # 0.0 # 5.0 # legs\n", -1); }),
            ErrorCode::kInvalidInput);
}

TEST(PlanLongText, ErrorsNameTheInputInterval) {
  // A long text (cut into pieces) next to a text that never drives a body part: the message
  // names the input line, not a piece.
  const std::string msg = test::error_message_of(
      [] { plan_of("walk # 0.0 # 30.0 # legs\nnothing # 5.0 # 6.0\n", 200); });
  EXPECT_NE(msg.find("long.txt:2"), std::string::npos) << msg;
}

}  // namespace
}  // namespace stmc
