// glTF 2.0 binary (.glb) export of a Motion: a 22-joint SMPL-named node hierarchy with an
// animation, and a small rigid-skinned body mesh so the motion shows in any viewer
// (docs/formats.md, "glTF").
//
// Axes: glTF is Y-up, metres, +Z forward. Points map from our Z-up frame as
// (x, y, z) -> (x, z, -y) (a proper rotation of -90 degrees about X, as for BVH), rotations are
// conjugated by it; the rest pose then faces +Z (glTF's front), its left is +X.
//
// Nodes 0..21 are the SMPL body joints in SMPL order (motion/skeleton.h names and parents);
// node 22 is the skinned mesh (a root, no transform, as the spec wants). Node translations are
// the rest offsets of the skeleton fitted to the motion (motion/pose_fit.h fit_skeleton, as for
// BVH); their default rotation is the identity (T-pose), the pelvis' default translation is the
// first frame's. The animation "motion" has one LINEAR sampler per joint rotation (unit
// quaternions, glTF order x y z w, sign kept continuous over frames) and one for the pelvis
// translation; keyframe times are t / fps seconds. Composing the nodes' transforms reproduces
// the motion's joints up to the fit's error (GltfWriteReport).
#pragma once

#include <string>

#include "stmc/motion.h"

namespace stmc::io {

struct GltfWriteReport {
  // max over frames and the 24 joints of |node FK - motion.joints| (m), of the fitted skeleton
  // the file carries (before rounding to float32).
  double max_joint_error_m = 0;
};

// The .glb bytes. Throws Error(kInvalidInput) when the motion does not validate.
// `bones_from`: the motion whose bone lengths the skeleton takes (default: `motion`'s own).
std::string write_glb(const Motion& motion, GltfWriteReport* report = nullptr,
                      const Motion* bones_from = nullptr);

}  // namespace stmc::io
