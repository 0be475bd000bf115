#include "data/deepmimic_source.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/file_util.h"
#include "core/json_input.h"
#include "motion/rotation.h"
#include "stmc/error.h"

namespace stmc::data {
// Vec3 is a std::array, so its operators (motion/rotation.h) are not found by ADL.
using motion::operator+;
using motion::operator*;

namespace {

using motion::Mat3;
using motion::Quat;
using motion::Vec3;

constexpr int kFrameValues = 44;

enum class JointKind { kRoot, kSpherical, kRevolute, kFixed };

struct Joint {
  const char* name;
  int parent;
  Vec3 offset;  // from the parent joint, in the parent's frame (m)
  JointKind kind;
  int column;  // first column of its rotation in a frame row (-1: none)
};

// humanoid3d: joints in the order of a frame row, then the fixed points.
const std::vector<Joint>& skeleton() {
  static const std::vector<Joint> j = {
      {"root", -1, {0, 0, 0}, JointKind::kRoot, 4},
      {"chest", 0, {0, 0.236151, 0}, JointKind::kSpherical, 8},
      {"neck", 1, {0, 0.223894, 0}, JointKind::kSpherical, 12},
      {"right_hip", 0, {0, 0, 0.084887}, JointKind::kSpherical, 16},
      {"right_knee", 3, {0, -0.421546, 0}, JointKind::kRevolute, 20},
      {"right_ankle", 4, {0, -0.40987, 0}, JointKind::kSpherical, 21},
      {"right_shoulder", 1, {-0.02405, 0.2435, 0.18311}, JointKind::kSpherical, 25},
      {"right_elbow", 6, {0, -0.274788, 0}, JointKind::kRevolute, 29},
      {"left_hip", 0, {0, 0, -0.084887}, JointKind::kSpherical, 30},
      {"left_knee", 8, {0, -0.421546, 0}, JointKind::kRevolute, 34},
      {"left_ankle", 9, {0, -0.40987, 0}, JointKind::kSpherical, 35},
      {"left_shoulder", 1, {-0.02405, 0.2435, -0.18311}, JointKind::kSpherical, 39},
      {"left_elbow", 11, {0, -0.274788, 0}, JointKind::kRevolute, 43},
      {"right_wrist", 7, {0, -0.258947, 0}, JointKind::kFixed, -1},
      {"left_wrist", 12, {0, -0.258947, 0}, JointKind::kFixed, -1},
      // The foot box (0.177 m long, centred 0.045 m ahead of the ankle): its front, at the sole.
      {"right_toe", 5, {0.1335, -0.05, 0}, JointKind::kFixed, -1},
      {"left_toe", 10, {0.1335, -0.05, 0}, JointKind::kFixed, -1},
      // The head sphere (centre 0.175 m above the neck, radius 0.1025).
      {"head", 2, {0, 0.175, 0}, JointKind::kFixed, -1},
      {"head_top", 2, {0, 0.2775, 0}, JointKind::kFixed, -1},
  };
  return j;
}

const char* kFieldNames[kFrameValues] = {"dt",
                                         "root x",
                                         "root y",
                                         "root z",
                                         "root w",
                                         "root qx",
                                         "root qy",
                                         "root qz",
                                         "chest w",
                                         "chest qx",
                                         "chest qy",
                                         "chest qz",
                                         "neck w",
                                         "neck qx",
                                         "neck qy",
                                         "neck qz",
                                         "right hip w",
                                         "right hip qx",
                                         "right hip qy",
                                         "right hip qz",
                                         "right knee",
                                         "right ankle w",
                                         "right ankle qx",
                                         "right ankle qy",
                                         "right ankle qz",
                                         "right shoulder w",
                                         "right shoulder qx",
                                         "right shoulder qy",
                                         "right shoulder qz",
                                         "right elbow",
                                         "left hip w",
                                         "left hip qx",
                                         "left hip qy",
                                         "left hip qz",
                                         "left knee",
                                         "left ankle w",
                                         "left ankle qx",
                                         "left ankle qy",
                                         "left ankle qz",
                                         "left shoulder w",
                                         "left shoulder qx",
                                         "left shoulder qy",
                                         "left shoulder qz",
                                         "left elbow"};

// Local rotation of joint `j` in frame row `f` as a unit quaternion.
Quat local_rotation(const Joint& j, const double* f) {
  switch (j.kind) {
    case JointKind::kRoot:
    case JointKind::kSpherical: {
      Quat q{f[j.column], f[j.column + 1], f[j.column + 2], f[j.column + 3]};
      const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
      for (auto& x : q) x /= n;
      return q;
    }
    case JointKind::kRevolute:
      return motion::axis_angle_to_quat({0, 0, f[j.column]});
    case JointKind::kFixed:
      break;
  }
  return {1, 0, 0, 0};
}

// World positions of all joints and points for one pose (local rotations per joint, root pos).
void pose_positions(const std::vector<Quat>& rot, const Vec3& root, std::vector<double>* out) {
  const auto& sk = skeleton();
  std::vector<Mat3> g(sk.size());
  std::vector<Vec3> p(sk.size());
  for (size_t i = 0; i < sk.size(); ++i) {
    const Mat3 local = motion::quat_to_matrix(rot[i]);
    if (sk[i].parent < 0) {
      g[i] = local;
      p[i] = root;
    } else {
      g[i] = g[sk[i].parent] * local;
      p[i] = p[sk[i].parent] + g[sk[i].parent] * sk[i].offset;
    }
    for (int c = 0; c < 3; ++c) out->push_back(p[i][c]);
  }
}

}  // namespace

std::vector<std::string> deepmimic_joint_names() {
  std::vector<std::string> v;
  for (const auto& j : skeleton()) v.emplace_back(j.name);
  return v;
}

SourceMotion parse_deepmimic_motion(const std::string& text, const std::string& label, double fps) {
  if (!(fps > 0)) throw_invalid(label + ": the sampling rate must be positive");
  nlohmann::json doc;
  if (const auto err = core::parse_json_input(text, doc))
    throw_format(label + ": not a DeepMimic motion (JSON: " + core::describe(*err) + ")");
  if (!doc.is_object() || !doc.contains("Frames") || !doc["Frames"].is_array())
    throw_format(label +
                 ": no \"Frames\" array (a DeepMimic motion is {\"Loop\": ..., "
                 "\"Frames\": [[dt, root x y z, root w x y z, ...], ...]})");
  const auto& frames = doc["Frames"];
  if (frames.empty()) throw_format(label + ": \"Frames\" is empty");
  const int n_keys = static_cast<int>(frames.size());
  std::vector<std::array<double, kFrameValues>> rows(n_keys);
  for (int k = 0; k < n_keys; ++k) {
    const auto& f = frames[k];
    const std::string where = label + ": Frames[" + std::to_string(k) + "]";
    if (!f.is_array() || f.size() != kFrameValues)
      throw_format(
          where + " has " + (f.is_array() ? std::to_string(f.size()) : "no") +
          " values, expected 44 (dt, root position 3, root quaternion w x y z, chest 4, "
          "neck 4, right hip 4, right knee 1, right ankle 4, right shoulder 4, right "
          "elbow 1, left hip 4, left knee 1, left ankle 4, left shoulder 4, left elbow 1)");
    for (int c = 0; c < kFrameValues; ++c) {
      if (!f[c].is_number() || !std::isfinite(f[c].get<double>()))
        throw_format(where + "[" + std::to_string(c) + "] (" + kFieldNames[c] +
                     ") is not a finite number");
      rows[k][c] = f[c].get<double>();
    }
    if (rows[k][0] < 0) throw_format(where + "[0] (dt) is negative");
    for (const auto& j : skeleton()) {
      if (j.kind != JointKind::kRoot && j.kind != JointKind::kSpherical) continue;
      const double* q = &rows[k][j.column];
      if (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] < 1e-12)
        throw_format(where + "[" + std::to_string(j.column) + ".." + std::to_string(j.column + 3) +
                     "] (" + j.name + " quaternion w x y z) is zero");
    }
  }
  // Key times: frame k starts at the sum of the dts before it.
  std::vector<double> times(n_keys, 0.0);
  for (int k = 1; k < n_keys; ++k) times[k] = times[k - 1] + rows[k - 1][0];
  const double duration = times.back();

  const auto& sk = skeleton();
  SourceMotion m;
  m.joint_names = deepmimic_joint_names();
  m.fps = fps;
  m.n_frames = static_cast<int>(std::floor(duration * fps + 1e-6)) + 1;
  {  // the rest pose: every rotation zero, the root at its first height
    std::vector<Quat> rot(sk.size(), Quat{1, 0, 0, 0});
    pose_positions(rot, {0, rows[0][2], 0}, &m.rest_positions);
  }
  size_t key = 0;
  std::vector<Quat> rot(sk.size());
  for (int i = 0; i < m.n_frames; ++i) {
    const double t = std::min(i / fps, duration);
    while (key + 1 < times.size() && times[key + 1] <= t) ++key;
    const size_t next = std::min(key + 1, times.size() - 1);
    const double span = times[next] - times[key];
    const double w = span > 0 ? std::clamp((t - times[key]) / span, 0.0, 1.0) : 0.0;
    const double* a = rows[key].data();
    const double* b = rows[next].data();
    for (size_t j = 0; j < sk.size(); ++j)
      rot[j] = motion::quat_slerp(local_rotation(sk[j], a), local_rotation(sk[j], b), w);
    const Vec3 root{(1 - w) * a[1] + w * b[1], (1 - w) * a[2] + w * b[2],
                    (1 - w) * a[3] + w * b[3]};
    pose_positions(rot, root, &m.positions);
  }
  return m;
}

SourceMotion load_deepmimic_motion(const std::string& path, double fps) {
  return parse_deepmimic_motion(core::read_file(path), path, fps);
}

}  // namespace stmc::data
