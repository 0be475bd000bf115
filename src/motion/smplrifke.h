// The 205-d "smplrifke" motion representation of MDM-SMPL (spec §6), in double precision:
// encode = `smpldata_to_smplrifkefeats`, decode = `smplrifkefeats_to_smpldata`
// (reference src/tools/smplrifke_feats.py). Z-up, metres, radians, 20 fps.
//
// Feature layout per frame (spec §6 table):
//   [0]        pelvis height above the sequence's lowest joint (m)
//   [1:3]      pelvis XY velocity in the heading frame (m/frame; last frame extrapolated)
//   [3]        heading angular velocity (rad/frame, wrapped to [-pi, pi])
//   [4:136]    22 x 6D rotations (first two matrix rows); joint 0 with its heading removed
//   [136:205]  SMPL joints 1..23 relative to the pelvis (XY in the heading frame, Z vs pelvis)
//
// Lengths. The reference encoder needs T >= 3 (it indexes vel[-2] of the T-1 differences).
// Here T = 2 is also accepted, extrapolating with zero acceleration (the last velocity is
// repeated); T < 2 is rejected: no velocity can be defined from one frame. The reference
// decoder fails on T = 1 (it indexes an empty cumsum); here T >= 1 is decoded naturally
// (heading = first_angle, trajectory = 0 on frame 0).
#pragma once

#include <vector>

#include "stmc/motion.h"

namespace stmc::motion::smplrifke {

inline constexpr int kNumFeats = 205;
inline constexpr int kRootHeight = 0;     // [T] feature 0
inline constexpr int kVelXY = 1;          // [T, 2] features 1..2
inline constexpr int kVelHeading = 3;     // [T] feature 3
inline constexpr int kRot6d = 4;          // [T, 22, 6] features 4..135
inline constexpr int kLocalJoints = 136;  // [T, 23, 3] features 136..204
inline constexpr int kMinEncodeFrames = 2;

// Heading of the first decoded frame. The reference function default is 0, but every joint
// output of the reference (`extract_joints`, hence MTT evaluation and the golden sampling
// joints) decodes with pi, so pi is the default here.
inline constexpr double kExtractJointsFirstAngle = 3.14159265358979323846;
inline constexpr double kReferenceDefaultFirstAngle = 0.0;

// The reference's `smpldata` dict: what decode returns.
struct SmplData {
  int n_frames = 0;
  std::vector<double> poses;   // [T, 22, 3] axis-angle; joint 0 = global orient (world)
  std::vector<double> trans;   // [T, 3] the pelvis position, not the SMPL transl (spec §6)
  std::vector<double> joints;  // [T, 24, 3]
};

// poses: [T, 22, 3] axis-angle (joint 0 = global orient); joints: [T, 24, 3] (m, Z-up).
// Returns feats [T, 205]. The SMPL transl is not needed (the reference ignores it).
// Throws Error(kInvalidInput) on T < 2, a size mismatch or a non-finite value.
std::vector<double> encode(const double* poses, const double* joints, int n_frames);
std::vector<double> encode(const std::vector<double>& poses, const std::vector<double>& joints,
                           int n_frames);
std::vector<double> encode(const Motion& motion);

// feats: [T, 205] (unnormalized). Returns poses/trans/joints. Throws Error(kInvalidInput) on
// T < 1 or a non-finite feature (naming the frame and feature).
SmplData decode(const double* feats, int n_frames, double first_angle = kExtractJointsFirstAngle);
// float32 input (model output) is widened to double, then decoded in double.
SmplData decode(const float* feats, int n_frames, double first_angle = kExtractJointsFirstAngle);
// n_frames = feats.size() / 205 (the size must be a positive multiple of 205).
SmplData decode(const std::vector<double>& feats, double first_angle = kExtractJointsFirstAngle);
SmplData decode(const std::vector<float>& feats, double first_angle = kExtractJointsFirstAngle);

// decode() packaged as a Motion at `fps` (20, the representation's rate).
Motion decode_motion(const double* feats, int n_frames,
                     double first_angle = kExtractJointsFirstAngle, double fps = 20.0);
Motion decode_motion(const float* feats, int n_frames,
                     double first_angle = kExtractJointsFirstAngle, double fps = 20.0);
Motion to_motion(SmplData data, double fps = 20.0);

}  // namespace stmc::motion::smplrifke
