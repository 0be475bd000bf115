#include "io/gltf_writer.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/file_util.h"
#include "io/body_mesh.h"
#include "motion/pose_fit.h"
#include "motion/skeleton.h"

namespace stmc::io {

using motion::Mat3;
using motion::Vec3;
using motion::operator*;
using motion::operator+;
using nlohmann::json;

namespace {

// glTF 2.0 constants (spec §3.6.2, §4.4).
constexpr int kFloat = 5126, kUnsignedByte = 5121, kUnsignedShort = 5123;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;
constexpr uint32_t kGlbMagic = 0x46546C67, kChunkJson = 0x4E4F534A, kChunkBin = 0x004E4942;
constexpr int kMeshNode = kNumBodyJoints;

// C maps our Z-up frame to glTF's Y-up one: C v = (x, z, -y).
Vec3 yup(const Vec3& v) {
  return {v[0], v[2], -v[1]};
}
Mat3 yup(const Mat3& r) {
  Mat3 c;
  c.m = {1, 0, 0, 0, 0, 1, 0, -1, 0};
  return c * r * motion::transpose(c);
}

// The binary chunk and the accessors into it; every buffer view starts 4-byte aligned.
struct Builder {
  std::string bin;
  json views = json::array();
  json accessors = json::array();

  int add_view(const void* data, size_t bytes, int target) {
    while (bin.size() % 4 != 0) bin.push_back('\0');
    json v = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes}};
    if (target != 0) v["target"] = target;
    bin.append(static_cast<const char*>(data), bytes);
    views.push_back(v);
    return static_cast<int>(views.size()) - 1;
  }

  // A float accessor over `values` (count * width floats) in its own view, with min/max (as
  // the float32 values written, so they match what a validator reads back).
  int add_floats(const std::vector<float>& values, int width, const char* type, int target,
                 bool bounds) {
    const size_t count = values.size() / static_cast<size_t>(width);
    const int view = add_view(values.data(), values.size() * sizeof(float), target);
    json a = {{"bufferView", view}, {"componentType", kFloat}, {"count", count}, {"type", type}};
    if (bounds) {
      std::vector<double> lo(width, 1e300), hi(width, -1e300);
      for (size_t i = 0; i < values.size(); ++i) {
        const size_t c = i % static_cast<size_t>(width);
        lo[c] = std::min(lo[c], static_cast<double>(values[i]));
        hi[c] = std::max(hi[c], static_cast<double>(values[i]));
      }
      a["min"] = lo;
      a["max"] = hi;
    }
    accessors.push_back(a);
    return static_cast<int>(accessors.size()) - 1;
  }

  int add_accessor(int view, int component, size_t count, const char* type) {
    accessors.push_back(
        {{"bufferView", view}, {"componentType", component}, {"count", count}, {"type", type}});
    return static_cast<int>(accessors.size()) - 1;
  }
};

void push(std::vector<float>& out, const Vec3& v) {
  for (double x : v) out.push_back(static_cast<float>(x));
}

// Unit quaternion (x, y, z, w) in float32, normalised after rounding.
std::array<float, 4> to_xyzw(const Mat3& r) {
  const motion::Quat q = motion::matrix_to_quat(r);  // (w, x, y, z)
  std::array<float, 4> f = {static_cast<float>(q[1]), static_cast<float>(q[2]),
                            static_cast<float>(q[3]), static_cast<float>(q[0])};
  double n = 0;
  for (float x : f) n += static_cast<double>(x) * x;
  n = std::sqrt(n);
  for (float& x : f) x = static_cast<float>(x / n);
  return f;
}

json mesh_json(Builder& b, const BodyMesh& mesh) {
  std::vector<float> pos, nrm, weights;
  std::vector<uint8_t> joints;
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    push(pos, yup(mesh.positions[i]));
    push(nrm, yup(mesh.normals[i]));
    // Rigid skinning: one influence of weight 1, the unused ones joint 0 with weight 0.
    joints.insert(joints.end(), {mesh.joints[i], 0, 0, 0});
    weights.insert(weights.end(), {1.0f, 0.0f, 0.0f, 0.0f});
  }
  const int p = b.add_floats(pos, 3, "VEC3", kArrayBuffer, true);
  const int n = b.add_floats(nrm, 3, "VEC3", kArrayBuffer, false);
  const int j = b.add_accessor(b.add_view(joints.data(), joints.size(), kArrayBuffer),
                               kUnsignedByte, mesh.positions.size(), "VEC4");
  const int w = b.add_floats(weights, 4, "VEC4", kArrayBuffer, false);
  const int idx = b.add_accessor(
      b.add_view(mesh.indices.data(), mesh.indices.size() * sizeof(uint16_t), kElementArrayBuffer),
      kUnsignedShort, mesh.indices.size(), "SCALAR");
  json prim = {{"attributes", {{"POSITION", p}, {"NORMAL", n}, {"JOINTS_0", j}, {"WEIGHTS_0", w}}},
               {"indices", idx},
               {"material", 0},
               {"mode", 4}};
  return {{"name", "body"}, {"primitives", json::array({prim})}};
}

void append_u32(std::string& s, uint32_t v) {
  for (int k = 0; k < 4; ++k) s.push_back(static_cast<char>((v >> (8 * k)) & 0xFF));
}

}  // namespace

std::string write_glb(const Motion& motion, GltfWriteReport* report, const Motion* bones_from) {
  const motion::FittedSkeleton fit = motion::fit_skeleton(motion, bones_from);
  if (report != nullptr) report->max_joint_error_m = fit.max_joint_error_m;
  const int n_frames = motion.n_frames;
  const Vec3 pelvis0{motion.trans[0], motion.trans[1], motion.trans[2]};

  // Rest (bind) pose, Z-up: the T-pose with the pelvis where it is at frame 0.
  std::array<Vec3, kNumJoints> rest{};
  rest[0] = pelvis0;
  for (int j = 1; j < kNumJoints; ++j) rest[j] = rest[motion::kSmplParents[j]] + fit.offsets[j];

  Builder b;
  json nodes = json::array();
  for (int j = 0; j < kNumBodyJoints; ++j) {
    json node = {{"name", std::string(motion::kSmplJointNames[j])}};
    const Vec3 t = yup(j == 0 ? pelvis0 : fit.offsets[j]);
    node["translation"] = {static_cast<float>(t[0]), static_cast<float>(t[1]),
                           static_cast<float>(t[2])};
    json children = json::array();
    for (int c = 1; c < kNumBodyJoints; ++c)
      if (motion::kSmplParents[c] == j) children.push_back(c);
    if (!children.empty()) node["children"] = children;
    nodes.push_back(node);
  }
  nodes.push_back({{"name", "body"}, {"mesh", 0}, {"skin", 0}});

  // Inverse bind matrices: the bind pose has no rotation, so each is a translation by
  // -rest_j (column-major 4x4).
  std::vector<float> ibm;
  for (int j = 0; j < kNumBodyJoints; ++j) {
    const Vec3 r = yup(rest[j]);
    const std::array<double, 16> m = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -r[0], -r[1], -r[2], 1};
    for (double x : m) ibm.push_back(static_cast<float>(x));
  }
  json joints = json::array();
  for (int j = 0; j < kNumBodyJoints; ++j) joints.push_back(j);
  const json skin = {{"name", "smpl_body"},
                     {"joints", joints},
                     {"skeleton", 0},
                     {"inverseBindMatrices", b.add_floats(ibm, 16, "MAT4", 0, false)}};
  const json mesh = mesh_json(b, build_body_mesh(rest));

  // Animation: times, the pelvis translation and the 22 local rotations (Y-up).
  std::vector<float> times, trans;
  std::vector<std::vector<float>> rot(kNumBodyJoints);
  std::array<std::array<float, 4>, kNumBodyJoints> prev{};
  for (int t = 0; t < n_frames; ++t) {
    times.push_back(static_cast<float>(t / motion.fps));
    push(trans, yup(Vec3{motion.trans[3 * t], motion.trans[3 * t + 1], motion.trans[3 * t + 2]}));
    const auto& g = fit.globals[static_cast<size_t>(t)];
    for (int j = 0; j < kNumBodyJoints; ++j) {
      const int par = motion::kSmplParents[j];
      auto q = to_xyzw(yup(par < 0 ? g[j] : motion::transpose(g[par]) * g[j]));
      // q and -q are the same rotation; keep the one nearest the previous key so that
      // interpolation takes the short way.
      double d = 0;
      for (int k = 0; k < 4; ++k) d += static_cast<double>(q[k]) * prev[j][k];
      if (t > 0 && d < 0)
        for (float& x : q) x = -x;
      prev[j] = q;
      rot[j].insert(rot[j].end(), q.begin(), q.end());
    }
  }
  const int time_acc = b.add_floats(times, 1, "SCALAR", 0, true);  // input needs min/max
  json samplers = json::array(), channels = json::array();
  auto add_channel = [&](int output, int node, const char* path) {
    samplers.push_back({{"input", time_acc}, {"output", output}, {"interpolation", "LINEAR"}});
    channels.push_back(
        {{"sampler", samplers.size() - 1}, {"target", {{"node", node}, {"path", path}}}});
  };
  add_channel(b.add_floats(trans, 3, "VEC3", 0, false), 0, "translation");
  for (int j = 0; j < kNumBodyJoints; ++j)
    add_channel(b.add_floats(rot[j], 4, "VEC4", 0, false), j, "rotation");
  while (b.bin.size() % 4 != 0) b.bin.push_back('\0');

  const json doc = {
      {"asset", {{"version", "2.0"}, {"generator", "stmc.cpp"}}},
      {"scene", 0},
      {"scenes", json::array({{{"name", "stmc"}, {"nodes", json::array({0, kMeshNode})}}})},
      {"nodes", nodes},
      {"meshes", json::array({mesh})},
      {"skins", json::array({skin})},
      {"materials", json::array({{{"name", "body"},
                                  {"pbrMetallicRoughness",
                                   {{"baseColorFactor", {0.62, 0.66, 0.74, 1.0}},
                                    {"metallicFactor", 0.0},
                                    {"roughnessFactor", 0.8}}}}})},
      {"animations",
       json::array({{{"name", "motion"}, {"samplers", samplers}, {"channels", channels}}})},
      {"accessors", b.accessors},
      {"bufferViews", b.views},
      {"buffers", json::array({{{"byteLength", b.bin.size()}}})},
      {"extras", {{"fps", motion.fps}, {"frames", n_frames}}}};

  std::string js = doc.dump();
  while (js.size() % 4 != 0) js.push_back(' ');  // the JSON chunk is padded with spaces
  std::string out;
  append_u32(out, kGlbMagic);
  append_u32(out, 2);
  append_u32(out, static_cast<uint32_t>(12 + 8 + js.size() + 8 + b.bin.size()));
  append_u32(out, static_cast<uint32_t>(js.size()));
  append_u32(out, kChunkJson);
  out += js;
  append_u32(out, static_cast<uint32_t>(b.bin.size()));
  append_u32(out, kChunkBin);
  out += b.bin;
  return out;
}

}  // namespace stmc::io
