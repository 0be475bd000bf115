// BVH (Biovision hierarchy) reader for any skeleton, plus generic BVH forward kinematics.
//
// Accepts what real exporters write (Bandai Namco, ACCAD/MotionBuilder, CMU, Blender): any
// joint names (a name may contain spaces), 0 to 6 channels per joint in any order, position
// channels on non-root joints, End Site blocks (optionally named), CRLF or LF, tabs, braces on
// their own line or not. Errors are Error(kFormat) naming the file and line.
//
// Channel semantics (the common convention, and Blender's importer/exporter):
//   - rotation channels, in file order: R = R_a0(v0) R_a1(v1) R_a2(v2) (degrees), e.g.
//     "Zrotation Xrotation Yrotation" gives R = Rz Rx Ry (column vectors);
//   - position channels REPLACE the corresponding OFFSET component as the joint's translation
//     in its parent's frame (the root's position channels are its absolute position); OFFSET is
//     the rest value and is used for components without a channel;
//   - world: W_j = W_parent R_j, p_j = p_parent + W_parent t_j (root: W = R, p = t).
// Units and axes are the file's own (no conversion here).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "motion/rotation.h"

namespace stmc::io {

enum class BvhChannel { kXposition, kYposition, kZposition, kXrotation, kYrotation, kZrotation };

struct BvhNode {
  std::string name;  // End Sites: "<parent name>_end" (or the name written after "End Site")
  int parent = -1;   // index in Bvh::nodes; -1 for the root
  motion::Vec3 offset{};
  std::vector<BvhChannel> channels;
  int first_channel = 0;  // column of its first channel in a frame row
  bool end_site = false;
  int line = 0;  // 1-based line of its ROOT/JOINT/End Site keyword
};

struct Bvh {
  std::vector<BvhNode> nodes;  // file (depth-first) order: a parent precedes its children
  int n_channels = 0;
  int n_frames = 0;
  double frame_time = 0;       // seconds
  std::vector<double> frames;  // [n_frames, n_channels], file units and degrees

  // Index of the node named `name`, or -1.
  int find(const std::string& name) const;
  double value(int frame, int column) const {
    return frames[static_cast<size_t>(frame) * n_channels + column];
  }
};

// `label` names the source in error messages (a path, or "<memory>").
// Bounds of the reader (docs/reliability.md). A motion capture take of an hour at 120 fps is
// 432,000 frames; skeletons have under 200 joints.
inline constexpr uint64_t kMaxBvhFileBytes = uint64_t(512) << 20;  // 512 MiB
inline constexpr int kMaxBvhNodes = 1000;                          // joints and end sites
inline constexpr int kMaxBvhDepth = 256;                           // JOINT nesting
inline constexpr long kMaxBvhFrames = 1000000;
inline constexpr double kMaxBvhFrameJoints = 2e7;  // frames x joints (the poses in memory)

Bvh parse_bvh(const std::string& text, const std::string& label = "<memory>");
Bvh load_bvh(const std::string& path);

struct BvhLocalTransform {
  motion::Mat3 rotation;
  motion::Vec3 translation{};
};

// The local transform of `node` at `frame` (channel semantics above).
BvhLocalTransform bvh_local_transform(const Bvh& bvh, int node, int frame);

// World positions of every node (joints and End Sites) per frame: [n_frames, n_nodes, 3].
std::vector<double> bvh_world_positions(const Bvh& bvh);

// World rotations W_j of every node at one frame (End Sites get their parent's).
std::vector<motion::Mat3> bvh_world_rotations(const Bvh& bvh, int frame);

}  // namespace stmc::io
