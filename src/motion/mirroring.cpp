#include "motion/mirroring.h"

#include <string>

#include "stmc/error.h"

namespace stmc::motion {

namespace {

void check_size(const char* what, size_t got, size_t per_frame, int n_frames) {
  if (n_frames < 1) throw_invalid("mirror: n_frames must be at least 1");
  const size_t expected = per_frame * static_cast<size_t>(n_frames);
  if (got != expected)
    throw_invalid(std::string("mirror: ") + what + " has " + std::to_string(got) +
                  " values, expected " + std::to_string(expected));
}

// Permutes n_joints 3-vectors per frame by kSmplFlipPerm and multiplies by `sign`.
std::vector<double> permute_and_flip(const std::vector<double>& in, int n_frames, int n_joints,
                                     const std::array<double, 3>& sign) {
  std::vector<double> out(in.size());
  for (int t = 0; t < n_frames; ++t)
    for (int j = 0; j < n_joints; ++j) {
      const size_t dst = (static_cast<size_t>(t) * n_joints + j) * 3;
      const size_t src = (static_cast<size_t>(t) * n_joints + kSmplFlipPerm[j]) * 3;
      for (int k = 0; k < 3; ++k) out[dst + k] = sign[k] * in[src + k];
    }
  return out;
}

}  // namespace

std::vector<double> mirror_poses(const std::vector<double>& poses, int n_frames) {
  check_size("poses [T, 22, 3]", poses.size(), kNumBodyJoints * 3, n_frames);
  return permute_and_flip(poses, n_frames, kNumBodyJoints, {1.0, -1.0, -1.0});
}

std::vector<double> mirror_trans(const std::vector<double>& trans, int n_frames) {
  check_size("trans [T, 3]", trans.size(), 3, n_frames);
  std::vector<double> out = trans;
  for (int t = 0; t < n_frames; ++t) out[static_cast<size_t>(t) * 3] = -trans[t * 3];
  return out;
}

std::vector<double> mirror_joints(const std::vector<double>& joints, int n_frames) {
  check_size("joints [T, 24, 3]", joints.size(), kNumJoints * 3, n_frames);
  return permute_and_flip(joints, n_frames, kNumJoints, {-1.0, 1.0, 1.0});
}

Motion mirror_motion(const Motion& motion) {
  motion.validate();
  Motion out;
  out.fps = motion.fps;
  out.n_frames = motion.n_frames;
  out.poses = mirror_poses(motion.poses, motion.n_frames);
  out.trans = mirror_trans(motion.trans, motion.n_frames);
  out.joints = mirror_joints(motion.joints, motion.n_frames);
  return out;
}

}  // namespace stmc::motion
