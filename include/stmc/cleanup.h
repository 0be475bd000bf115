// Post-processing of a decoded motion (docs/cleanup.md): one fixed skeleton whose forward
// kinematics gives the joints, then foot contacts held in place by two-bone leg IK.
// Torch-free and deterministic; the engine's callers (generate, serve, render) run it by
// default, `eval run` only with --cleanup.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "stmc/motion.h"

namespace stmc {

// How a decoded motion's separately decoded joints and rotations become one skeleton.
enum class SkeletonSource {
  kRotations,  // the decoded rotations (de-jittered), their FK on the fixed skeleton; default
  kFitJoints,  // rotations fitted to the decoded joint positions (motion/pose_fit.h)
};
// "fit" or "rotations"; Error(kInvalidInput) otherwise.
SkeletonSource parse_skeleton_source(const std::string& name);
std::string skeleton_source_name(SkeletonSource source);

struct CleanupOptions {
  // One skeleton: bone lengths fixed at their medians over the motion, joints = FK of the
  // rotations. The foot clean-up needs it (it is done first whenever `feet` is set).
  bool one_skeleton = true;
  SkeletonSource skeleton = SkeletonSource::kRotations;
  // kRotations: the skeleton's bone lengths (m, SMPL joint order, each joint's distance to its
  // parent; joint 0 unused). Unset: the medians over the motion. The engine sets a pose
  // keyframe's own skeleton here, so the keyframe's joints come out where it put them.
  std::optional<std::array<double, 24>> bone_lengths;
  // kRotations: weight w of the 3-tap filter on each joint's local rotation (quaternions):
  // w q[t-1] + (1 - 2w) q[t] + w q[t+1]; 0.25 = the binomial [1 2 1] / 4; 0 = as decoded.
  double rotation_smoothing = 0.25;
  bool feet = true;
  double floor_z = 0.0;  // m: the data's floor (each training clip's lowest joint is at 0)
  // Contact detection, per heel (ankle joint) and toe (foot joint), with hysteresis: a contact
  // starts when the joint is within `contact_height` of its planted height and slower than
  // `contact_speed` (horizontal), and lasts while it stays within `release_height` and slower
  // than `release_speed`. Contacts shorter than `min_contact_frames` are dropped.
  double contact_height = 0.05;  // m
  double release_height = 0.08;  // m
  double contact_speed = 0.6;    // m/s
  double release_speed = 1.0;    // m/s
  int min_contact_frames = 3;
  // A held heel or toe is moved at most this far (horizontally) from its decoded place; frames
  // of a contact farther from its anchor keep the decoded path (a foot dragged along).
  double max_hold_shift = 0.08;  // m
  // How far the root may be lowered so a leg reaches its held foot (0: never; the IK then
  // stretches the leg as far as it goes and the foot stops short).
  double max_root_drop = 0.0;  // m
  // Swing clearance: a foot that is not in contact but skims the floor (below contact_height,
  // faster than release_speed) is raised to contact_height + 1 cm (docs/cleanup.md).
  bool clearance = true;
  double blend_s = 0.2;  // the hold fades in and out over this long before and after a contact
  // A loop (Timeline::loop; the engine sets it): the rotation smoothing wraps around the seam
  // (frame 0's neighbour is the last frame), and a contact that touches either end is kept
  // however short (it goes on across the seam).
  bool wrap = false;
};

// One held contact: joint 7/8 (heel: the ankle joint) or 10/11 (toe: the foot joint) held at
// `anchor` (m, Z-up) over frames [begin, end).
struct ContactSpan {
  int joint = 0;
  int begin = 0, end = 0;
  double anchor[3] = {};
};

struct CleanupReport {
  bool one_skeleton = false;
  bool feet = false;
  // Of the motion as decoded: the largest range (max - min over frames) of a bone's length.
  double bone_length_variation_cm = 0;
  // The largest move of a joint from the decoded joints to the one skeleton's.
  double skeleton_change_cm = 0;
  int contacts = 0;                 // heel and toe contacts held, both feet
  double contact_fraction[2] = {};  // left, right foot: fraction of frames with a contact
  double max_foot_shift_cm = 0;     // the largest move of an ankle or toe by the foot clean-up
  double max_root_shift_cm = 0;     // the largest vertical move of the root (both directions)
  int changed_frames = 0;           // frames the foot clean-up changed
  int lifted_frames = 0;            // foot-frames raised by the swing clearance
  std::vector<ContactSpan> spans;   // every held contact, in time order per joint
};

// In place. Validates the motion first (Error(kInvalidInput) naming the array).
CleanupReport clean_motion(Motion& motion, const CleanupOptions& options = {});

}  // namespace stmc
