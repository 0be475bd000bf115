// Left/right mirroring of SMPL motions for training-data augmentation (spec §6 data pipeline
// step 2, reference smpl_mirroring.py): the mirror is the reflection x -> -x of the Z-up world.
//   poses:  joints permuted by the PARE flip permutation, axis-angle (y, z) negated
//           (M R(a) M = R((a_x, -a_y, -a_z)) for M = diag(-1, 1, 1));
//   trans:  x negated;
//   joints: x negated, left/right swapped.
// With a left/right-symmetric rest skeleton, FK(mirrored poses, mirrored trans) equals the
// mirrored FK joints. Mirroring twice is the identity.
#pragma once

#include <array>
#include <vector>

#include "stmc/motion.h"

namespace stmc::motion {

// PARE's SMPL_JOINTS_FLIP_PERM over the 24 joints (the first 22 are the body joints):
// mirrored joint j takes its values from joint kSmplFlipPerm[j]. An involution.
inline constexpr std::array<int, kNumJoints> kSmplFlipPerm = {
    0, 2, 1, 3, 5, 4, 6, 8, 7, 9, 11, 10, 12, 14, 13, 15, 17, 16, 19, 18, 21, 20, 23, 22};

// Each throws Error(kInvalidInput) when the size is not n_frames x (per-frame size).
std::vector<double> mirror_poses(const std::vector<double>& poses, int n_frames);    // [T, 22, 3]
std::vector<double> mirror_trans(const std::vector<double>& trans, int n_frames);    // [T, 3]
std::vector<double> mirror_joints(const std::vector<double>& joints, int n_frames);  // [T, 24, 3]

// All three arrays of a Motion (validated first); fps and n_frames are kept.
Motion mirror_motion(const Motion& motion);

}  // namespace stmc::motion
