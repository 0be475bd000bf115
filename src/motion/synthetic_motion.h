// Procedural demo motions built with our FK and rest pose (no model needed): fixtures for tests,
// `stmc export --demo NAME`, and the pictures in docs/.
#pragma once

#include <string>
#include <vector>

#include "stmc/motion.h"

namespace stmc::motion {

// "walk": walks forward (-Y at the start) at ~1.1 m/s with arm swing, turning left by 90 degrees
//         in the middle; "wave": stands and waves the right hand above the head.
const std::vector<std::string>& synthetic_motion_names();

// A motion of `n_frames` frames at `fps`, pelvis starting above the origin, feet near z = 0.
// Throws Error(kInvalidInput) for an unknown name (listing the known ones) or n_frames < 1.
Motion make_synthetic_motion(const std::string& name, int n_frames = 120, double fps = 20.0);

}  // namespace stmc::motion
