#include "sampler/crop_grouping.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <set>

#include "core/file_util.h"
#include "stmc/error.h"
#include "test_support.h"

using namespace stmc::sampler;

namespace {

// Every (crop, pass) appears in exactly one group, padded to at least its length.
void expect_partition(const std::vector<ForwardGroup>& groups, const std::vector<BatchRow>& rows) {
  std::multiset<std::pair<int, bool>> want, got;
  for (const BatchRow& r : rows) want.insert({r.crop, r.uncond});
  for (const ForwardGroup& g : groups) {
    for (const BatchRow& r : g.rows) {
      got.insert({r.crop, r.uncond});
      EXPECT_LE(r.length, g.padded_length);
    }
  }
  EXPECT_EQ(want, got);
}

}  // namespace

TEST(CropGrouping, RowsCfgPassesAndZeroLengthCrops) {
  const auto rows = make_rows({160, 70, 10, 0}, true, {false, false, true, true});
  // Text crops: cond + uncond; the transition: one pass; the empty crop: dropped.
  ASSERT_EQ(rows.size(), 5u);
  EXPECT_EQ(make_rows({160, 70}, false, {}).size(), 2u);  // guidance 1: cond only
  EXPECT_THROW(make_rows({1, 2}, true, {true}), stmc::Error);
}

TEST(CropGrouping, SingleBatchPadsEverythingToTheLongest) {
  const auto rows = make_rows({160, 70, 10, 10}, true, {});
  const auto groups = group_rows(rows, {GroupingPolicy::kSingleBatch, 4, 0});
  ASSERT_EQ(groups.size(), 1u);
  EXPECT_EQ(groups[0].padded_length, 160);
  expect_partition(groups, rows);
  const GroupingStats s = grouping_stats(groups);
  EXPECT_EQ(s.real_frames, 2 * (160 + 70 + 10 + 10));
  EXPECT_EQ(s.padded_frames, 8 * 160);
  EXPECT_DOUBLE_EQ(s.waste(), 1.0 - 500.0 / 1280.0);
}

TEST(CropGrouping, ByLengthFindsTheCheapestCut) {
  const auto rows = make_rows({160, 150, 10, 10, 12}, false, {});
  // Two groups: {160, 150} and {12, 10, 10}: 2·160 + 3·12 = 356 padded frames.
  const auto g2 = group_rows(rows, {GroupingPolicy::kByLength, 2, 0});
  ASSERT_EQ(g2.size(), 2u);
  EXPECT_EQ(grouping_stats(g2).padded_frames, 356);
  expect_partition(g2, rows);
  // Three groups: {160}, {150}, {12, 10, 10} = 160 + 150 + 36.
  const auto g3 = group_rows(rows, {GroupingPolicy::kByLength, 3, 0});
  EXPECT_EQ(grouping_stats(g3).padded_frames, 346);
  // A cut that saves less than min_saving_frames is not made.
  const auto g3c = group_rows(rows, {GroupingPolicy::kByLength, 3, 20});
  EXPECT_EQ(g3c.size(), 2u);
  const auto same =
      group_rows(make_rows({50, 50, 50}, false, {}), {GroupingPolicy::kByLength, 3, 1});
  EXPECT_EQ(same.size(), 1u);
  EXPECT_TRUE(group_rows({}, {}).empty());
  EXPECT_THROW(group_rows(rows, {GroupingPolicy::kByLength, 0, 0}), stmc::Error);
}

// The padding waste of the MTT plans (500 timelines at l = 10 and l = 20), before (the
// reference: two forwards, cond then uncond, every crop padded to the longest) and after (one
// forward per length group, transitions run once, default options).
TEST(CropGrouping, PaddingWasteOnMttPlans) {
  for (const char* file : {"plans_mtt_l10.json", "plans_mtt_l20.json"}) {
    const auto j = nlohmann::json::parse(stmc::core::read_file(stmc::test::golden_path(file)));
    GroupingStats before, after;
    int forwards_before = 0, forwards_after = 0, n_plans = 0;
    for (const auto& plan : j.at("plans")) {
      const auto lengths = plan.at("lengths").get<std::vector<int>>();
      const auto texts = plan.at("texts").get<std::vector<std::string>>();
      std::vector<bool> is_trans;
      for (const auto& t : texts) is_trans.push_back(t.empty());
      // Reference: each pass is a separate forward of all crops padded to the longest.
      const auto ref = grouping_stats(
          group_rows(make_rows(lengths, false, {}), {GroupingPolicy::kSingleBatch, 1, 0}));
      before.real_frames += 2 * ref.real_frames;
      before.padded_frames += 2 * ref.padded_frames;
      forwards_before += 2;
      const auto ours = grouping_stats(group_rows(make_rows(lengths, true, is_trans), {}));
      after.real_frames += ours.real_frames;
      after.padded_frames += ours.padded_frames;
      forwards_after += ours.forwards;
      EXPECT_LE(ours.padded_frames, 2 * ref.padded_frames);
      ++n_plans;
    }
    ASSERT_GT(n_plans, 0) << file << " has no \"plans\"";
    std::printf(
        "[ golden  ] %s: %d plans; padding waste before %.1f%% (%.2f forwards/step, %lld "
        "frames), after %.1f%% (%.2f forwards/step, %lld frames)\n",
        file, n_plans, 100 * before.waste(), double(forwards_before) / n_plans,
        before.padded_frames / n_plans, 100 * after.waste(), double(forwards_after) / n_plans,
        after.padded_frames / n_plans);
    EXPECT_LT(after.waste(), before.waste());
  }
}
