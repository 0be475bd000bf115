// A Motion from a BVH file with the SMPL joint names, as `stmc export` / `stmc generate` write
// it (io/bvh_writer.h: Y-up, centimetres, hands as the wrists' End Sites). Used by
// load_motion_file so that `stmc render` and `stmc export` take our own BVH files back.
#pragma once

#include <string>

#include "io/bvh_reader.h"
#include "stmc/motion.h"

namespace stmc::io {

// Joints from the BVH's own forward kinematics mapped back to our Z-up metres
// ((x, y, z) -> (x, -z, y) / 100); poses are the BVH local rotations conjugated back to our
// frame (the writer's conjugation undone); trans is the pelvis. Throws Error(kFormat) naming
// the file and the first missing SMPL joint when the hierarchy is not ours (other skeletons
// need retargeting: `stmc data build`, docs/data.md).
Motion motion_from_smpl_bvh(const Bvh& bvh, const std::string& label);

}  // namespace stmc::io
