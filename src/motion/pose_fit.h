// Fitting joint rotations to joint positions, for exporters that drive a fixed-length skeleton
// (BVH, glTF) from a Motion.
//
// Why: a generated motion's joints and rotations are decoded from separate features (spec §6),
// so they are not exactly consistent, and our rest skeleton (rest_pose.h) differs from the source
// skeleton; FK of the decoded rotations alone would drift from the motion's joints by centimetres.
//
// Method, per frame, in the world frame (Z-up):
//   1. G_j = decoded global rotations (G_0 = R_0, G_j = G_parent R_j, kinematics.h).
//   2. Walking the tree from the pelvis (p_0 = motion.trans), with p_j the fitted skeleton's
//      position of joint j so far: for a joint j with one child c, Q = the minimal rotation
//      (shortest arc) taking G_j o_c onto joints[c] - p_j; G_j <- Q G_j. The bone then points
//      from where the skeleton put joint j at the observed child, and keeps the decoded twist
//      about itself.
//   3. For a joint with several children (pelvis: hips + spine1; spine3: neck + collars):
//      Q = the best-fit rotation (Kabsch, solved with Horn's quaternion method) taking the
//      vectors {G_j o_c} onto {joints[c] - p_j}; G_j <- Q G_j.
//   4. Leaves (feet 10/11, head 15) keep their decoded global rotation.
//   Then p_c = p_j + G_j o_c for the children.
// o_c are the rest offsets (rest_pose.h). Aiming each bone from the fitted parent rather than
// from the observed one stops errors from adding up along a chain: a joint's error is about
// its own bone's length mismatch (plus the multi-child fit residual), not the sum over the
// chain.
#pragma once

#include <array>
#include <vector>

#include "motion/rotation.h"
#include "stmc/motion.h"

namespace stmc::motion {

using FrameRotations = std::array<Mat3, kNumBodyJoints>;

// The rotation Q minimising sum_i |Q a_i - b_i|^2 (Horn 1987); identity when degenerate.
Mat3 best_fit_rotation(const std::vector<Vec3>& a, const std::vector<Vec3>& b);

// The shortest-arc rotation taking direction a onto direction b (need not be unit vectors);
// identity when either is (near) zero.
Mat3 shortest_arc(const Vec3& a, const Vec3& b);

// Fitted global rotations per frame [T][22] for `motion` and the rest offsets (rest_pose.h).
std::vector<FrameRotations> fit_global_rotations(const Motion& motion,
                                                 const std::array<Vec3, kNumJoints>& offsets);

// FK of global rotations over a fixed skeleton: p_0 = pelvis (motion.trans), p_j = p_parent +
// G_parent o_j. Returns joints [T, 24, 3].
std::vector<double> skeleton_positions(const std::vector<FrameRotations>& globals,
                                       const std::vector<double>& pelvis,
                                       const std::array<Vec3, kNumJoints>& offsets);

// What the BVH and glTF exporters drive: the rest skeleton fitted to a motion (bone lengths =
// median_bone_lengths, offsets = rest_offsets, rest_pose.h) and the fitted global rotations.
struct FittedSkeleton {
  std::array<Vec3, kNumJoints> offsets{};  // parent-relative rest offsets (m, Z-up)
  std::vector<FrameRotations> globals;     // [T][22] fitted global rotations
  // max over frames and the 24 joints of |FK(globals, trans, offsets) - motion.joints| (m)
  double max_joint_error_m = 0;
};

// Validates the motion (Error(kInvalidInput)) and fits the skeleton. `bones_from` (optional):
// take the bone lengths from this motion's joints instead (an edit exported on its base's
// skeleton, so that its kept frames are written as the base's; docs/editing.md).
FittedSkeleton fit_skeleton(const Motion& motion, const Motion* bones_from = nullptr);

}  // namespace stmc::motion
