// A simple rigid-skinned body for viewers (glTF export): one ellipsoid per bone, each bound
// with weight 1 to the joint that moves it (the bone parent(j) -> j moves with parent(j)), plus
// a head and two toe pieces. Small on purpose: 26 pieces of 8 x 12 facets, 2808 vertices.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "motion/rotation.h"
#include "stmc/motion.h"

namespace stmc::io {

struct BodyMesh {
  std::vector<motion::Vec3> positions;  // bind (rest) pose, same frame as the input
  std::vector<motion::Vec3> normals;    // unit
  std::vector<uint8_t> joints;          // one joint (0..21) per vertex
  std::vector<uint16_t> indices;        // triangles, counter-clockwise seen from outside
};

// rest_world: the rest joints [24] (m, Z-up, the figure faces -Y); see rest_pose.h.
BodyMesh build_body_mesh(const std::array<motion::Vec3, kNumJoints>& rest_world);

}  // namespace stmc::io
