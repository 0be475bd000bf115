// A BVH file as a retargeting source: every node's world position per frame from the file's own
// forward kinematics (io/bvh_reader.h), in the file's units and axes.
#pragma once

#include <string>
#include <vector>

#include "data/retarget.h"

namespace stmc::io {
struct Bvh;
}

namespace stmc::data {

SourceMotion source_motion_from_bvh(const io::Bvh& bvh);
// The zero pose of the file's skeleton (every channel 0: the OFFSETs chained) [J, 3], for
// SourceMotion::rest_positions where the zero pose is the rig's rest pose.
std::vector<double> bvh_rest_positions(const io::Bvh& bvh);
// Throws Error(kIo) / Error(kFormat) naming the file.
SourceMotion load_source_motion(const std::string& path);

}  // namespace stmc::data
