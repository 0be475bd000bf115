#include "data/bvh_source.h"

#include <cmath>

#include "io/bvh_reader.h"
#include "stmc/error.h"

namespace stmc::data {

SourceMotion source_motion_from_bvh(const io::Bvh& bvh) {
  SourceMotion s;
  for (const auto& n : bvh.nodes) s.joint_names.push_back(n.name);
  s.n_frames = bvh.n_frames;
  if (!(bvh.frame_time > 0)) throw_format("BVH: the frame time must be positive");
  s.fps = 1.0 / bvh.frame_time;
  // Files write the frame time rounded ("0.0333333"): snap rates within 1e-4 of an integer.
  if (std::abs(s.fps - std::round(s.fps)) < 1e-4 * s.fps) s.fps = std::round(s.fps);
  s.positions = io::bvh_world_positions(bvh);
  return s;
}

std::vector<double> bvh_rest_positions(const io::Bvh& bvh) {
  std::vector<double> p(bvh.nodes.size() * 3, 0.0);
  for (size_t i = 0; i < bvh.nodes.size(); ++i) {
    const auto& n = bvh.nodes[i];
    for (int c = 0; c < 3; ++c)
      p[3 * i + c] = (n.parent < 0 ? 0.0 : p[3 * static_cast<size_t>(n.parent) + c]) + n.offset[c];
  }
  return p;
}

SourceMotion load_source_motion(const std::string& path) {
  return source_motion_from_bvh(io::load_bvh(path));
}

}  // namespace stmc::data
