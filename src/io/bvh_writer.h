// BVH export of a Motion: a 22-joint SMPL-named hierarchy, Y-up, centimetres.
//
// Axes: our frame is Z-up metres, the figure's rest pose faces -Y, its left is +X. BVH is
// conventionally Y-up, so points map as (x, y, z) -> (x, z, -y) * 100 (a proper rotation of
// -90 degrees about X, then metres -> cm); rotations are conjugated by the same matrix. In the
// BVH frame the rest pose therefore faces +Z, its left is +X, Y up (what most BVH tools
// expect). Blender's importer with its defaults (forward -Z, up Y) maps this back onto our Z-up
// frame exactly; use scale 0.01 for metres.
//
// Skeleton: the 22 SMPL body joints with the names of motion/skeleton.h, in SMPL tree order;
// the hands (joints 22/23) are the End Sites of the wrists. The leaves also get End Sites: the
// toes 5 cm forward of the feet (10/11), the head top 12 cm above the head (15). The root OFFSET
// is 0 and its position channels carry the pelvis (motion.trans): importers that add OFFSET and
// those that replace it agree. Other OFFSETs are the rest offsets: each bone's median length
// over the motion's frames along the SMPL T-pose direction (motion/rest_pose.h).
//
// Channels: root "Xposition Yposition Zposition Zrotation Xrotation Yrotation", joints
// "Zrotation Xrotation Yrotation" (R = Rz Rx Ry, degrees), Frame Time = 1 / fps.
// Rotations are the decoded ones fitted to the motion's joints (motion/pose_fit.h), so BVH FK
// reproduces the joints up to the bone-length variation of the motion (for our synthetic and
// the golden decoded motions: under 1 cm). Euler angles are kept continuous across frames
// (equivalent solution or +-360 degrees nearest to the previous frame) so that interpolating
// tools do not spin.
#pragma once

#include <string>

#include "motion/rotation.h"
#include "stmc/motion.h"

namespace stmc::io {

inline constexpr double kBvhUnitsPerMetre = 100.0;

// Our Z-up frame -> the BVH Y-up frame (no scaling): (x, y, z) -> (x, z, -y).
motion::Vec3 bvh_from_zup(const motion::Vec3& v);
// The inverse: (x, y, z) -> (x, -z, y).
motion::Vec3 zup_from_bvh(const motion::Vec3& v);

struct BvhWriteReport {
  // max over frames and the 24 joints of |BVH FK - motion.joints| (m), computed by the writer
  // from the values it writes (before rounding to the printed digits).
  double max_joint_error_m = 0;
};

// Throws Error(kInvalidInput) when the motion does not validate.
// `bones_from`: the motion whose bone lengths the skeleton takes (default: `motion`'s own).
std::string write_bvh(const Motion& motion, BvhWriteReport* report = nullptr,
                      const Motion* bones_from = nullptr);

}  // namespace stmc::io
