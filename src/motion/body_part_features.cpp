#include "motion/body_part_features.h"

#include <algorithm>

#include "motion/smplrifke.h"

namespace stmc::motion {

namespace {

using BP = BodyPart;

std::array<std::vector<int>, kNumBodyParts> build_tables() {
  namespace f = smplrifke;
  const auto& mapping = joint_body_parts();
  std::array<std::vector<int>, kNumBodyParts> tables;
  for (int p = 0; p < kNumBodyParts; ++p) {
    std::vector<int>& idx = tables[p];
    const auto in_part = [&](int j) { return static_cast<int>(mapping[j]) == p; };
    for (int j = 0; j < kNumBodyJoints; ++j)  // rotations: joints 0..21 have one
      if (in_part(j))
        for (int k = 0; k < 6; ++k) idx.push_back(f::kRot6d + 6 * j + k);
    for (int j = 1; j < kNumJoints; ++j)  // local positions: the pelvis is the origin
      if (in_part(j))
        for (int k = 0; k < 3; ++k) idx.push_back(f::kLocalJoints + 3 * (j - 1) + k);
    if (in_part(0))  // root height, XY velocity, heading velocity go with the pelvis
      for (int k = f::kRootHeight; k <= f::kVelHeading; ++k) idx.push_back(k);
  }
  return tables;
}

}  // namespace

const std::array<BodyPart, kNumJoints>& joint_body_parts() {
  // clang-format off
  static const std::array<BodyPart, kNumJoints> kMapping = {
      BP::kLegs,     // 0 pelvis
      BP::kLegs,     // 1 left_hip
      BP::kLegs,     // 2 right_hip
      BP::kSpine,    // 3 spine1
      BP::kLegs,     // 4 left_knee
      BP::kLegs,     // 5 right_knee
      BP::kSpine,    // 6 spine2
      BP::kLegs,     // 7 left_ankle
      BP::kLegs,     // 8 right_ankle
      BP::kSpine,    // 9 spine3
      BP::kLegs,     // 10 left_foot
      BP::kLegs,     // 11 right_foot
      BP::kHead,     // 12 neck
      BP::kLeftArm,  // 13 left_collar
      BP::kRightArm, // 14 right_collar
      BP::kHead,     // 15 head
      BP::kLeftArm,  // 16 left_shoulder
      BP::kRightArm, // 17 right_shoulder
      BP::kLeftArm,  // 18 left_elbow
      BP::kRightArm, // 19 right_elbow
      BP::kLeftArm,  // 20 left_wrist
      BP::kRightArm, // 21 right_wrist
      BP::kLeftArm,  // 22 left_hand
      BP::kRightArm, // 23 right_hand
  };
  // clang-format on
  return kMapping;
}

const std::vector<int>& body_part_feature_indices(BodyPart part) {
  static const auto kTables = build_tables();
  return kTables[static_cast<int>(part)];
}

std::vector<int> body_part_set_feature_indices(BodyPartSet parts) {
  std::vector<int> out;
  for (int p = 0; p < kNumBodyParts; ++p)
    if (has_body_part(parts, static_cast<BodyPart>(p))) {
      const auto& idx = body_part_feature_indices(static_cast<BodyPart>(p));
      out.insert(out.end(), idx.begin(), idx.end());
    }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace stmc::motion
