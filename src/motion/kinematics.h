// Forward kinematics of the SMPL body tree (column vectors, Z-up, metres):
//   G_0 = R_0, G_j = G_parent(j) R_j  (j = 1..21),
//   p_0 = trans + rest_0, p_j = p_parent(j) + G_parent(j) (rest_j - rest_parent(j))  (j = 1..23).
// Hands 22/23 have no rotation of their own. This is the convention of the golden repr files.
#pragma once

#include <array>
#include <vector>

#include "motion/rotation.h"
#include "stmc/motion.h"

namespace stmc::motion {

// poses: [T, 22, 3] axis-angle; trans: [T, 3]; rest_joints: [24, 3] absolute rest positions.
// Returns joints [T, 24, 3].
std::vector<double> forward_kinematics(const std::vector<double>& poses,
                                       const std::vector<double>& trans,
                                       const std::vector<double>& rest_joints, int n_frames);

// Global rotations [22] of one frame from its 22 local rotations.
std::array<Mat3, kNumBodyJoints> global_rotations(const std::array<Mat3, kNumBodyJoints>& local);

}  // namespace stmc::motion
