#include "motion/body_part_features.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "motion/smplrifke.h"
#include "test_support.h"

using namespace stmc;

// The derived table equals the reference's BP_INDEXES["smplrifke"] exactly, array order
// included (golden README §2, bp_indexes.json).
TEST(BodyPartFeatures, EqualsReferenceTable) {
  const auto j = nlohmann::json::parse(core::read_file(test::golden_path("bp_indexes.json")));
  const auto& table = j.at("smplrifke");
  ASSERT_EQ(table.size(), static_cast<size_t>(kNumBodyParts));
  int total = 0;
  for (int p = 0; p < kNumBodyParts; ++p) {
    const std::string name(kBodyPartNames[p]);
    ASSERT_TRUE(table.contains(name)) << name;
    const auto expected = table.at(name).get<std::vector<int>>();
    EXPECT_EQ(motion::body_part_feature_indices(static_cast<BodyPart>(p)), expected) << name;
    total += static_cast<int>(expected.size());
  }
  std::printf("[ golden  ] %d body parts, %d feature indices equal bp_indexes.json\n",
              kNumBodyParts, total);
}

TEST(BodyPartFeatures, PartitionAllFeatures) {
  std::vector<int> owner(motion::smplrifke::kNumFeats, -1);
  for (int p = 0; p < kNumBodyParts; ++p)
    for (int i : motion::body_part_feature_indices(static_cast<BodyPart>(p))) {
      ASSERT_GE(i, 0);
      ASSERT_LT(i, motion::smplrifke::kNumFeats);
      EXPECT_EQ(owner[i], -1) << "feature " << i << " in two parts";
      owner[i] = p;
    }
  for (int i = 0; i < motion::smplrifke::kNumFeats; ++i) EXPECT_NE(owner[i], -1) << i;
  const int expected_sizes[kNumBodyParts] = {39, 39, 82, 18, 27};  // spec §6 table
  for (int p = 0; p < kNumBodyParts; ++p)
    EXPECT_EQ(motion::body_part_feature_indices(static_cast<BodyPart>(p)).size(),
              static_cast<size_t>(expected_sizes[p]));
  // The root features go with the legs, listed last.
  const auto& legs = motion::body_part_feature_indices(BodyPart::kLegs);
  EXPECT_EQ(std::vector<int>(legs.end() - 4, legs.end()), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(motion::body_part_set_feature_indices(kAllBodyParts).size(), 205u);
  const auto arms = motion::body_part_set_feature_indices(body_part_bit(BodyPart::kLeftArm) |
                                                          body_part_bit(BodyPart::kRightArm));
  EXPECT_EQ(arms.size(), 78u);
  EXPECT_TRUE(std::is_sorted(arms.begin(), arms.end()));
}
