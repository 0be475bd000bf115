#include "io/bvh_motion.h"

#include <array>
#include <cmath>

#include "io/bvh_writer.h"
#include "motion/skeleton.h"
#include "stmc/error.h"

namespace stmc::io {

namespace {

// The writer's axis change as a matrix: v_bvh = C v_zup (bvh_from_zup).
motion::Mat3 zup_to_bvh_matrix() {
  motion::Mat3 c;
  c.m = {1, 0, 0, 0, 0, 1, 0, -1, 0};
  return c;
}

}  // namespace

Motion motion_from_smpl_bvh(const Bvh& bvh, const std::string& label) {
  // Nodes of the 24 SMPL joints; the hands are the wrists' End Sites ("left_wrist_end").
  std::array<int, kNumJoints> node{};
  for (int j = 0; j < kNumJoints; ++j) {
    const std::string name(motion::kSmplJointNames[static_cast<size_t>(j)]);
    int n = bvh.find(name);
    if (n < 0 && j >= kNumBodyJoints)
      n = bvh.find(std::string(motion::kSmplJointNames[static_cast<size_t>(
                       motion::kSmplParents[static_cast<size_t>(j)])]) +
                   "_end");
    if (n < 0)
      throw_format(label + ": BVH joint '" + name +
                   "' not found; only BVH files with the SMPL joint names that stmc writes are "
                   "read as motions (retarget other skeletons with `stmc data build`)");
    node[static_cast<size_t>(j)] = n;
  }
  if (bvh.n_frames < 1) throw_format(label + ": the BVH has no frames");
  if (!(bvh.frame_time > 0)) throw_format(label + ": the BVH 'Frame Time' must be positive");

  Motion m;
  m.fps = 1.0 / bvh.frame_time;
  // Our writer writes 1/fps with limited digits: snap 19.99999 back to 20.
  if (std::abs(m.fps - std::round(m.fps)) < 1e-3) m.fps = std::round(m.fps);
  m.n_frames = bvh.n_frames;
  const auto t_count = static_cast<size_t>(m.n_frames);
  m.poses.assign(t_count * kNumBodyJoints * 3, 0.0);
  m.trans.assign(t_count * 3, 0.0);
  m.joints.assign(t_count * kNumJoints * 3, 0.0);

  const std::vector<double> world = bvh_world_positions(bvh);  // [T, n_nodes, 3] BVH units
  const size_t n_nodes = bvh.nodes.size();
  const motion::Mat3 c = zup_to_bvh_matrix(), ct = motion::transpose(c);
  for (size_t t = 0; t < t_count; ++t) {
    for (size_t j = 0; j < kNumJoints; ++j) {
      const double* p = world.data() + (t * n_nodes + static_cast<size_t>(node[j])) * 3;
      const motion::Vec3 z = zup_from_bvh({p[0], p[1], p[2]});
      for (int k = 0; k < 3; ++k) m.joints[(t * kNumJoints + j) * 3 + k] = z[k] / kBvhUnitsPerMetre;
    }
    for (int k = 0; k < 3; ++k) m.trans[t * 3 + k] = m.joints[t * kNumJoints * 3 + k];
    for (size_t j = 0; j < kNumBodyJoints; ++j) {
      const motion::Mat3 r_bvh = bvh_local_transform(bvh, node[j], static_cast<int>(t)).rotation;
      const motion::Vec3 aa = motion::matrix_to_axis_angle(ct * r_bvh * c);
      for (int k = 0; k < 3; ++k) m.poses[(t * kNumBodyJoints + j) * 3 + k] = aa[k];
    }
  }
  try {
    m.validate();
  } catch (const Error& e) {
    throw_format(label + ": " + e.what());
  }
  return m;
}

}  // namespace stmc::io
