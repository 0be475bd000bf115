// A BVH file as a retargeting source: every node's world position per frame from the file's own
// forward kinematics (io/bvh_reader.h), in the file's units and axes.
#pragma once

#include <string>

#include "data/retarget.h"

namespace stmc::io {
struct Bvh;
}

namespace stmc::data {

SourceMotion source_motion_from_bvh(const io::Bvh& bvh);
// Throws Error(kIo) / Error(kFormat) naming the file.
SourceMotion load_source_motion(const std::string& path);

}  // namespace stmc::data
