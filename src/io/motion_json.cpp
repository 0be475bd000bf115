#include "io/motion_json.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "core/json_input.h"
#include "motion/rotation.h"
#include "motion/skeleton.h"
#include "stmc/error.h"

namespace stmc::io {

namespace {

using nlohmann::json;

double round6(double v) {
  const double r = std::round(v * 1e6) / 1e6;
  return r == 0 ? 0.0 : r;  // no "-0.0"
}

json vec(const double* v, int n) {
  json a = json::array();
  for (int i = 0; i < n; ++i) a.push_back(round6(v[i]));
  return a;
}

[[noreturn]] void fail(const std::string& label, const std::string& field,
                       const std::string& what) {
  throw_format(label + ": " + field + ": " + what);
}

const json& field(const json& j, const char* key, const std::string& label) {
  const auto it = j.find(key);
  if (it == j.end()) fail(label, key, "missing (see docs/formats.md for the motion JSON schema)");
  return *it;
}

// Reads an [n_frames][rows][cols] (rows = 0: [n_frames][cols]) array of finite numbers.
std::vector<double> read_array(const json& j, const char* key, int n_frames, int rows, int cols,
                               const std::string& label) {
  const json& a = field(j, key, label);
  if (!a.is_array() || static_cast<int>(a.size()) != n_frames)
    fail(label, key, "expected an array of n_frames = " + std::to_string(n_frames) + " entries");
  std::vector<double> out;
  out.reserve(static_cast<size_t>(n_frames) * std::max(rows, 1) * cols);
  auto read_row = [&](const json& r, const std::string& where) {
    if (!r.is_array() || static_cast<int>(r.size()) != cols)
      fail(label, where, "expected " + std::to_string(cols) + " numbers");
    for (const auto& v : r) {
      if (!v.is_number()) fail(label, where, "expected numbers");
      const double d = v.get<double>();
      if (!std::isfinite(d)) fail(label, where, "not a finite number");
      out.push_back(d);
    }
  };
  for (int t = 0; t < n_frames; ++t) {
    const std::string where = std::string(key) + "[" + std::to_string(t) + "]";
    if (rows == 0) {
      read_row(a[t], where);
      continue;
    }
    if (!a[t].is_array() || static_cast<int>(a[t].size()) != rows)
      fail(label, where, "expected " + std::to_string(rows) + " entries");
    for (int r = 0; r < rows; ++r) read_row(a[t][r], where + "[" + std::to_string(r) + "]");
  }
  return out;
}

}  // namespace

std::string write_motion_json(const Motion& motion) {
  motion.validate();
  json j;
  j["format"] = kMotionJsonFormat;
  j["version"] = kMotionJsonVersion;
  j["fps"] = motion.fps;
  j["n_frames"] = motion.n_frames;
  j["up_axis"] = "z";
  j["units"] = "m";
  j["rest_facing"] = "-y";
  j["joint_names"] = json::array();
  j["parents"] = json::array();
  for (int k = 0; k < kNumJoints; ++k) {
    j["joint_names"].push_back(std::string(motion::kSmplJointNames[k]));
    j["parents"].push_back(motion::kSmplParents[k]);
  }
  j["rotation_format"] = "quat_wxyz_local";
  json trans = json::array(), joints = json::array(), rots = json::array();
  for (int t = 0; t < motion.n_frames; ++t) {
    trans.push_back(vec(&motion.trans[3 * t], 3));
    json fj = json::array(), fr = json::array();
    for (int k = 0; k < kNumJoints; ++k)
      fj.push_back(vec(&motion.joints[(t * kNumJoints + k) * 3], 3));
    for (int k = 0; k < kNumBodyJoints; ++k) {
      const double* a = &motion.poses[(t * kNumBodyJoints + k) * 3];
      motion::Quat q = motion::axis_angle_to_quat({a[0], a[1], a[2]});
      if (q[0] < 0) q = {-q[0], -q[1], -q[2], -q[3]};
      fr.push_back(vec(q.data(), 4));
    }
    joints.push_back(std::move(fj));
    rots.push_back(std::move(fr));
  }
  j["trans"] = std::move(trans);
  j["joints"] = std::move(joints);
  j["rotations"] = std::move(rots);
  return j.dump() + "\n";
}

Motion parse_motion_json(const std::string& text, const std::string& label) {
  json j;
  if (const auto bad = core::parse_json_input(text, j)) {
    throw_format(label + ": not valid JSON: " + core::describe(*bad));
  }
  if (!j.is_object()) throw_format(label + ": a motion JSON file holds one object");
  const json& format = field(j, "format", label);
  if (!format.is_string() || format.get<std::string>() != kMotionJsonFormat)
    fail(label, "format", std::string("expected \"") + kMotionJsonFormat + "\"");
  const json& version = field(j, "version", label);
  if (!version.is_number_integer() || version.get<int>() < 1 ||
      version.get<int>() > kMotionJsonVersion)
    fail(label, "version",
         "unsupported (this build reads version " + std::to_string(kMotionJsonVersion) + ")");
  for (const char* key : {"up_axis", "units", "rotation_format"}) {
    const json& v = field(j, key, label);
    const std::string want = std::string(key) == "up_axis" ? "z"
                             : std::string(key) == "units" ? "m"
                                                           : "quat_wxyz_local";
    if (!v.is_string() || v.get<std::string>() != want)
      fail(label, key, "expected \"" + want + "\"");
  }
  const json& fps = field(j, "fps", label);
  if (!fps.is_number() || !(fps.get<double>() > 0) || !(fps.get<double>() <= kMaxMotionFps))
    fail(label, "fps", "expected a positive number of at most 1000");
  const json& nf = field(j, "n_frames", label);
  if (!nf.is_number_integer() || nf.get<long long>() < 1 || nf.get<long long>() > 10000000)
    fail(label, "n_frames", "expected a positive integer");
  const json& names = field(j, "joint_names", label);
  const json& parents = field(j, "parents", label);
  if (!names.is_array() || names.size() != kNumJoints || !parents.is_array() ||
      parents.size() != kNumJoints)
    fail(label, "joint_names", "expected the 24 SMPL joints");
  for (int k = 0; k < kNumJoints; ++k) {
    if (!names[k].is_string() || names[k].get<std::string>() != motion::kSmplJointNames[k])
      fail(label, "joint_names[" + std::to_string(k) + "]",
           "expected \"" + std::string(motion::kSmplJointNames[k]) + "\"");
    if (!parents[k].is_number_integer() || parents[k].get<int>() != motion::kSmplParents[k])
      fail(label, "parents[" + std::to_string(k) + "]",
           "expected " + std::to_string(motion::kSmplParents[k]));
  }

  Motion m;
  m.fps = fps.get<double>();
  m.n_frames = nf.get<int>();
  m.trans = read_array(j, "trans", m.n_frames, 0, 3, label);
  m.joints = read_array(j, "joints", m.n_frames, kNumJoints, 3, label);
  const auto quats = read_array(j, "rotations", m.n_frames, kNumBodyJoints, 4, label);
  m.poses.resize(static_cast<size_t>(m.n_frames) * kNumBodyJoints * 3);
  for (size_t i = 0; i < quats.size() / 4; ++i) {
    const motion::Quat q{quats[4 * i], quats[4 * i + 1], quats[4 * i + 2], quats[4 * i + 3]};
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (n < 1e-6) {
      const size_t t = i / kNumBodyJoints, k = i % kNumBodyJoints;
      fail(label, "rotations[" + std::to_string(t) + "][" + std::to_string(k) + "]",
           "zero quaternion");
    }
    const motion::Vec3 aa = motion::quat_to_axis_angle(q);
    for (int c = 0; c < 3; ++c) m.poses[3 * i + c] = aa[c];
  }
  try {
    m.validate();
  } catch (const Error& e) {
    throw Error(ErrorCode::kFormat, label + ": " + e.what());
  }
  return m;
}

Motion load_motion_json(const std::string& path) {
  return parse_motion_json(core::read_file(path, uint64_t(1) << 30, "a motion JSON file"), path);
}

}  // namespace stmc::io
