// The SMPL 22-joint body (+2 hand end points) kinematic tree, as used by the reference
// (spec §6, bptools.JOINT_NAMES["smpljoints"]).
#pragma once

#include <array>
#include <string_view>

#include "stmc/motion.h"

namespace stmc::motion {

// Parent of each of the 24 joints; -1 for the pelvis. Hands: 22 <- 20 (left wrist),
// 23 <- 21 (right wrist).
inline constexpr std::array<int, kNumJoints> kSmplParents = {
    -1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21};

inline constexpr std::array<std::string_view, kNumJoints> kSmplJointNames = {
    "pelvis",     "left_hip",    "right_hip",    "spine1",      "left_knee",     "right_knee",
    "spine2",     "left_ankle",  "right_ankle",  "spine3",      "left_foot",     "right_foot",
    "neck",       "left_collar", "right_collar", "head",        "left_shoulder", "right_shoulder",
    "left_elbow", "right_elbow", "left_wrist",   "right_wrist", "left_hand",     "right_hand"};

}  // namespace stmc::motion
