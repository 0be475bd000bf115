#include "io/amass_npz.h"

#include <cmath>

#include "stmc/error.h"

namespace stmc::io {

namespace {

constexpr int kAmassPoseJoints = 24;
constexpr int kNumBetas = 16;

const NpyArray& numeric(const Npz& npz, const char* name, const std::string& label) {
  if (!npz.has(name))
    throw_format(label + ": no array '" + name +
                 "' (an AMASS-style motion needs poses, trans, joints and mocap_framerate)");
  const NpyArray& a = npz.get(name);
  if (a.is_text) throw_format(label + ": array '" + name + "' holds text, expected numbers");
  return a;
}

std::string shape_str(const std::vector<int64_t>& s) {
  std::string out = "(";
  for (size_t i = 0; i < s.size(); ++i) out += (i ? ", " : "") + std::to_string(s[i]);
  return out + ")";
}

}  // namespace

Npz motion_to_amass_npz(const Motion& motion) {
  motion.validate();
  const int64_t t = motion.n_frames;
  std::vector<double> poses(static_cast<size_t>(t) * kAmassPoseJoints * 3, 0.0);
  for (int64_t f = 0; f < t; ++f)
    for (int k = 0; k < kNumBodyJoints * 3; ++k)
      poses[f * kAmassPoseJoints * 3 + k] = motion.poses[f * kNumBodyJoints * 3 + k];
  Npz npz;
  npz.add("poses", NpyArray::numeric(TensorData::from_f64({t, kAmassPoseJoints * 3}, poses)));
  npz.add("trans", NpyArray::numeric(TensorData::from_f64({t, 3}, motion.trans)));
  npz.add("mocap_framerate", NpyArray::scalar_f64(motion.fps));
  npz.add("joints", NpyArray::numeric(TensorData::from_f64({t, kNumJoints, 3}, motion.joints)));
  npz.add("betas", NpyArray::numeric(
                       TensorData::from_f64({kNumBetas}, std::vector<double>(kNumBetas, 0.0))));
  npz.add("gender", NpyArray::string("neutral"));
  return npz;
}

Motion motion_from_amass_npz(const Npz& npz, const std::string& label) {
  const auto& poses = numeric(npz, "poses", label).tensor;
  const auto& trans = numeric(npz, "trans", label).tensor;
  const auto& joints = numeric(npz, "joints", label).tensor;
  const NpyArray* fps = nullptr;
  for (const char* k : {"mocap_framerate", "mocap_frame_rate"})
    if (npz.has(k)) fps = &numeric(npz, k, label);
  if (fps == nullptr) throw_format(label + ": no array 'mocap_framerate' (frames per second)");
  if (poses.shape.size() != 2 || poses.shape[1] < kNumBodyJoints * 3)
    throw_format(label + ": 'poses' has shape " + shape_str(poses.shape) +
                 ", expected (T, 66) or wider");
  const int64_t t = poses.shape[0];
  if (t < 1) throw_format(label + ": 'poses' has no frames");
  if (trans.shape != std::vector<int64_t>{t, 3})
    throw_format(label + ": 'trans' has shape " + shape_str(trans.shape) + ", expected (" +
                 std::to_string(t) + ", 3)");
  if (joints.shape != std::vector<int64_t>{t, kNumJoints, 3})
    throw_format(label + ": 'joints' has shape " + shape_str(joints.shape) + ", expected (" +
                 std::to_string(t) + ", 24, 3) (SMPL joints with the two hands)");
  if (fps->tensor.numel() != 1) throw_format(label + ": 'mocap_framerate' must be a single number");

  Motion m;
  m.n_frames = static_cast<int>(t);
  m.fps = fps->tensor.to_f64()[0];
  const auto p = poses.to_f64();
  const int64_t width = poses.shape[1];
  m.poses.resize(static_cast<size_t>(t) * kNumBodyJoints * 3);
  for (int64_t f = 0; f < t; ++f)
    for (int k = 0; k < kNumBodyJoints * 3; ++k)
      m.poses[f * kNumBodyJoints * 3 + k] = p[f * width + k];
  m.trans = trans.to_f64();
  m.joints = joints.to_f64();
  try {
    m.validate();
  } catch (const Error& e) {
    throw_format(label + ": " + e.what());
  }
  return m;
}

Motion load_amass_npz(const std::string& path) {
  return motion_from_amass_npz(Npz::load(path), path);
}

}  // namespace stmc::io
