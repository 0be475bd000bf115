#include "motion/kinematics.h"

#include "motion/skeleton.h"
#include "stmc/error.h"

namespace stmc::motion {

std::array<Mat3, kNumBodyJoints> global_rotations(const std::array<Mat3, kNumBodyJoints>& local) {
  std::array<Mat3, kNumBodyJoints> g;
  g[0] = local[0];
  for (int j = 1; j < kNumBodyJoints; ++j) g[j] = g[kSmplParents[j]] * local[j];
  return g;
}

std::vector<double> forward_kinematics(const std::vector<double>& poses,
                                       const std::vector<double>& trans,
                                       const std::vector<double>& rest_joints, int n_frames) {
  const auto t_count = static_cast<size_t>(n_frames);
  if (poses.size() != t_count * kNumBodyJoints * 3 || trans.size() != t_count * 3 ||
      rest_joints.size() != kNumJoints * 3)
    throw_invalid("forward_kinematics: poses [T,22,3], trans [T,3] and rest [24,3] expected");
  std::vector<double> out(t_count * kNumJoints * 3);
  for (size_t t = 0; t < t_count; ++t) {
    std::array<Mat3, kNumBodyJoints> local;
    for (int j = 0; j < kNumBodyJoints; ++j) {
      const double* a = &poses[(t * kNumBodyJoints + j) * 3];
      local[j] = axis_angle_to_matrix({a[0], a[1], a[2]});
    }
    const auto g = global_rotations(local);
    double* p = &out[t * kNumJoints * 3];
    for (int c = 0; c < 3; ++c) p[c] = trans[t * 3 + c] + rest_joints[c];
    for (int j = 1; j < kNumJoints; ++j) {
      const int par = kSmplParents[j];
      const Vec3 bone{rest_joints[3 * j] - rest_joints[3 * par],
                      rest_joints[3 * j + 1] - rest_joints[3 * par + 1],
                      rest_joints[3 * j + 2] - rest_joints[3 * par + 2]};
      const Vec3 d = g[par] * bone;
      for (int c = 0; c < 3; ++c) p[3 * j + c] = p[3 * par + c] + d[c];
    }
  }
  return out;
}

}  // namespace stmc::motion
