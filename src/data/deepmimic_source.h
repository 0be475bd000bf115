// DeepMimic motion files (xbpeng/DeepMimic data/motions/humanoid3d_*.txt) as retargeting
// sources.
//
// The file is JSON: {"Loop": "none"|"wrap", "Frames": [[...], ...]}, each frame 44 numbers:
//   dt (s, the time to the next frame), root position (3, m), root rotation (quaternion w x y z),
//   chest (4), neck (4), right hip (4), right knee (1 angle, rad), right ankle (4),
//   right shoulder (4), right elbow (1), left hip (4), left knee (1), left ankle (4),
//   left shoulder (4), left elbow (1).
// Rotations are local to the parent joint; knees and elbows turn about their local Z axis. The
// skeleton is the humanoid3d character's (data/characters/humanoid3d.txt): Y-up, facing +X, the
// right side at +Z, joint offsets in metres. Its points: root (the pelvis), chest, neck, hips,
// knees, ankles, shoulders, elbows, wrists; and, from the character's body shapes, a toe point
// per foot (the front of the foot box), a head point (the centre of the head sphere) and the
// head top. Frame times are uneven in some files, so the clip is resampled at a fixed rate
// (slerp of the local rotations, lerp of the root) from time 0 to the sum of the dts before the
// last frame.
#pragma once

#include <string>

#include "data/retarget.h"

namespace stmc::data {

// Throws Error(kFormat) naming the file (its `label`) and the field: not JSON, no "Frames", a
// frame of the wrong length, a negative or non-finite dt, a zero quaternion.
SourceMotion parse_deepmimic_motion(const std::string& text, const std::string& label, double fps);
SourceMotion load_deepmimic_motion(const std::string& path, double fps);

// The joint and point names of the DeepMimic skeleton (the "deepmimic" retarget table's).
std::vector<std::string> deepmimic_joint_names();

}  // namespace stmc::data
