// The rest (T-pose) skeleton used by our exporters and synthetic motions, in the reference frame
// (Z-up, metres, the figure faces -Y and its left is +X; spec §6, golden README §3).
//
// The table below is ours: unit bone directions of the SMPL body in its rest pose, rounded and
// made left/right symmetric (mirror x), checked against the SMPL rest joints of the golden repr
// files (angles within 4 degrees). Lengths are not fixed: exporters take each bone's median
// length from the motion being exported (median_bone_lengths), so the rest skeleton fits that
// motion; kDefaultBoneLengths (a ~1.75 m adult) is used for synthetic motions.
#pragma once

#include <array>
#include <vector>

#include "motion/rotation.h"
#include "stmc/motion.h"

namespace stmc::motion {

// Unit direction of bone parent(j) -> j in the rest pose, j = 1..23 (entry 0 is zero).
const std::array<Vec3, kNumJoints>& rest_bone_directions();

// Length (m) of bone parent(j) -> j of the default figure, j = 1..23 (entry 0 is zero).
const std::array<double, kNumJoints>& default_bone_lengths();

// Rest offsets (parent-relative vectors, m) = length_j * direction_j; entry 0 is zero.
std::array<Vec3, kNumJoints> rest_offsets(const std::array<double, kNumJoints>& lengths);

// Absolute rest joint positions [24, 3] with the pelvis at the origin, in the layout of
// forward_kinematics' `rest_joints` (so FK gives pelvis = trans).
std::vector<double> rest_joints_from_lengths(const std::array<double, kNumJoints>& lengths);

// Median over frames of |joints[t, j] - joints[t, parent(j)]| for j = 1..23 (entry 0 is zero).
// A bone of (near) zero median length gets the default length scaled by the motion's size, so
// the rest skeleton always has a usable direction. joints: [T, 24, 3].
std::array<double, kNumJoints> median_bone_lengths(const std::vector<double>& joints, int n_frames);

// The largest range (max - min over frames) of a bone's length, over the bones j = 1..23 (m);
// 0 for a rigid skeleton. joints: [T, 24, 3].
double max_bone_length_range(const std::vector<double>& joints, int n_frames);

}  // namespace stmc::motion
