// Retargeting of motion capture from any source skeleton onto the SMPL 22-joint body (+2 hand
// points) in the reference's frame (Z-up, metres; spec §6). See docs/data.md for the design.
//
// Method (position-driven, "direction matching"): per frame, the source skeleton's world joint
// positions (from its own FK) are mapped through a per-source joint table onto 24 SMPL target
// points; then, in SMPL tree order, each SMPL joint's global rotation is the rotation that points
// its rest bone (taken from our SMPL rest skeleton) along the observed source bone:
//   - pelvis (0) and spine3 (9) get a full frame from two directions (hips / upper arms
//     left-right, plus the spine up direction), so their twist (heading, torso turn) is kept;
//   - every other joint gets the minimal rotation (swing) from its parent-transported rest bone
//     to the observed bone, so the twist about a limb's own axis is the parent's;
//   - joints without a usable child target (feet 10/11; head 15 unless the source has a head-top
//     point; a wrist whose hand point coincides with it) keep the parent's orientation.
// Why not map the source's joint rotations through rest offsets: three of the four sources
// (Bandai Namco, ACCAD, iClone CC) have zero poses that are not a natural rest pose (the body
// lies along +X, limbs folded), so offsets calibrated at the zero pose give wrong twists, and the
// source rotations carry twist bones and pre-rotations we do not need. Directions are what the
// 205-d features and the joint-based evaluation see.
// Positions are then recomputed by SMPL FK from our rest skeleton, so bone lengths are constant;
// the pelvis trajectory is the source's scaled by SMPL leg length / source leg length, so the
// feet of the SMPL body keep the source's stride. The clip is put on the ground (lowest joint
// over the clip at z = 0) and its first pelvis XY at the origin, then resampled to the output
// rate (slerp of local rotations, lerp of the pelvis, FK again).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "stmc/motion.h"

namespace stmc::data {

// World positions of a source skeleton's joints, as given by its own FK (e.g. a BVH reader).
struct SourceMotion {
  std::vector<std::string> joint_names;  // [J]; end sites may be included ("Head_end", ...)
  int n_frames = 0;
  double fps = 0;
  std::vector<double> positions;  // [T, J, 3] in the source's units and axes
  // Optional: the skeleton's rest (bind) pose [J, 3] in the same units and axes, as the file
  // defines it (FBX/glTF node transforms, DeepMimic's zero rotations). Used to find the up axis
  // of UpAxis::kAuto tables and by check_rest_pose(); empty: frame 0 stands in.
  std::vector<double> rest_positions;
};

// A target point: the position of source joint chain[0] when the chain has one joint, else the
// point at arc-length fraction `t` (0..1) along the polyline through the chain's joints (used
// for SMPL's three spine joints on sources with one to four spine joints).
struct JointTarget {
  std::vector<std::string> chain;
  double t = 0;
  bool empty() const { return chain.empty(); }
};

// kAuto: the up axis is the one of +-X, +-Y, +-Z closest to pelvis -> neck in the rest pose
// (FBX and glTF scenes differ in their axis conventions, and some BVH files are Z-up).
enum class UpAxis { kY, kZ, kAuto };

// How one source skeleton maps onto SMPL.
struct RetargetTable {
  std::string name;  // "bandai", "accad", "reactidle", "iclone", "cmu"
  UpAxis up = UpAxis::kY;
  // Targets of the 24 SMPL joints (kSmplJointNames order). An empty target means the joint is
  // placed by FK only (and its parent keeps the grandparent's orientation). The pelvis, hips,
  // knees, ankles, neck, shoulders, elbows and wrists must have targets.
  std::array<JointTarget, kNumJoints> joints;
  // Optional top-of-head point: gives the head (15) its own orientation.
  JointTarget head_top;
};

// The built-in tables. Throws Error(kInvalidInput) for an unknown name, listing the known ones.
const RetargetTable& retarget_table(const std::string& name);
std::vector<std::string> retarget_table_names();
// The first built-in table whose joints all exist in `joint_names`, or nullptr.
const RetargetTable* detect_retarget_table(const std::vector<std::string>& joint_names);

// The rest pose of a source skeleton, detected from its rest positions (SourceMotion::
// rest_positions, or frame 0), not assumed: the mean angle of the two upper arms (shoulder ->
// elbow) below the horizontal. T-pose: under 20 degrees; A-pose: 20 to 65; arms down: over 65;
// arms up: above the horizontal by more than 20. The retargeter matches bone directions against
// our own SMPL rest skeleton, so a T- or A-pose rest changes nothing in its result (a test
// checks that both give the same motion); the check is reported per source so that a rig whose
// rest is neither (or whose arms are mapped wrongly) is seen.
struct RestPoseCheck {
  std::string kind;          // "T-pose", "A-pose", "arms down", "arms up"
  double arm_angle_deg = 0;  // mean of both arms, degrees below the horizontal
  double left_deg = 0, right_deg = 0;
};
RestPoseCheck check_rest_pose(const SourceMotion& src, const RetargetTable& table);

struct RetargetOptions {
  double out_fps = 20.0;
  // Our SMPL rest skeleton [24, 3] (absolute rest joint positions, Z-up, m, facing -Y).
  std::vector<double> rest_joints;
};

// Quality numbers of one retargeted clip, measured at the source rate before resampling.
struct RetargetReport {
  // Mean over frames of |SMPL joint - mapped source target| (m) after the source is scaled to
  // the SMPL leg length and both are put on the same ground; [24], NaN where there is no target.
  std::array<double, kNumJoints> joint_error{};
  // Mean over frames of the angle (degrees) between SMPL bone parent(j) -> j and the mapped
  // source bone; [24] (entry 0 and bones without both targets: NaN). Near 0 where the bone is
  // driven by direction matching; the collars and the torso show the approximations.
  std::array<double, kNumJoints> bone_angle_deg{};
  double scale = 0;  // source units -> metres (SMPL leg length / source leg length)
  // Fraction of frames whose head is above the pelvis.
  double upright_fraction = 0;
  // Foot skating (m/s): mean horizontal speed of the feet (SMPL 10/11) over the frames where a
  // foot is within 5 cm of the ground, for the SMPL result and for the mapped source points
  // (same scale and ground). Their difference is what retargeting adds.
  double foot_skate = 0;
  double source_foot_skate = 0;
};

// Retargets one clip. Throws Error(kInvalidInput) naming the joint when a table joint is missing
// from `src`, when `src` has fewer than 2 frames, or when its sizes disagree.
Motion retarget(const SourceMotion& src, const RetargetTable& table, const RetargetOptions& opts,
                RetargetReport* report = nullptr);

// Resamples a Motion to `out_fps`: slerp of each local rotation, lerp of the pelvis, joints by
// FK from `rest_joints`. The last output frame is the last time <= the clip's end.
Motion resample_motion(const Motion& m, double out_fps, const std::vector<double>& rest_joints);

// Joints [T, 24, 3] of a Motion whose `trans` is the pelvis position (Motion's convention), by
// SMPL FK from `rest_joints`.
std::vector<double> motion_joints_from_poses(const std::vector<double>& poses,
                                             const std::vector<double>& pelvis, int n_frames,
                                             const std::vector<double>& rest_joints);

}  // namespace stmc::data
