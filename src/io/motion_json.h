// Motion JSON: the interchange format of the web viewer and `stmc export` (schema in
// docs/formats.md). One object:
//   {"format": "stmc-motion", "version": 1, "fps": 20, "n_frames": T,
//    "up_axis": "z", "units": "m", "rest_facing": "-y",
//    "joint_names": [24 names], "parents": [24 ints, -1 for the pelvis],
//    "rotation_format": "quat_wxyz_local",
//    "trans":     [T][3]      pelvis position (m),
//    "joints":    [T][24][3]  joint positions (m),
//    "rotations": [T][22][4]  per joint the SMPL local rotation as a unit quaternion (w, x, y, z),
//                             w >= 0; joint 0 = the global orientation (world frame)}
// Values are rounded to 1e-6 (1 micrometre; quaternions 1e-6) to keep files small.
#pragma once

#include <string>

#include "stmc/motion.h"

namespace stmc::io {

inline constexpr const char* kMotionJsonFormat = "stmc-motion";
inline constexpr int kMotionJsonVersion = 1;

std::string write_motion_json(const Motion& motion);

// Validates everything before returning: Error(kFormat) naming `label` and the field, e.g.
// "run.json: joints[12][3]: expected 3 numbers".
Motion parse_motion_json(const std::string& text, const std::string& label = "<memory>");
Motion load_motion_json(const std::string& path);

}  // namespace stmc::io
