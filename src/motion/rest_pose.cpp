#include "motion/rest_pose.h"

#include <algorithm>

#include "motion/skeleton.h"
#include "stmc/error.h"

namespace stmc::motion {

namespace {

// Un-normalised directions (x = figure's left, y = backward, z = up); normalised on first use.
// Left joints have x > 0, their right twins the same vector with x negated.
constexpr std::array<Vec3, kNumJoints> kRawDirections = {{
    {0.0, 0.0, 0.0},        // 0 pelvis (root)
    {0.60, 0.05, -0.80},    // 1 left_hip: out and down from the pelvis
    {-0.60, 0.05, -0.80},   // 2 right_hip
    {0.0, 0.20, 1.0},       // 3 spine1: up, slightly back
    {0.09, -0.03, -1.0},    // 4 left_knee: thigh, down
    {-0.09, -0.03, -1.0},   // 5 right_knee
    {0.0, -0.02, 1.0},      // 6 spine2: up
    {-0.03, 0.12, -1.0},    // 7 left_ankle: shin, down, slightly back
    {0.03, 0.12, -1.0},     // 8 right_ankle
    {0.0, -0.45, 0.90},     // 9 spine3: up and forward (short)
    {0.19, -0.89, -0.41},   // 10 left_foot: forward and down to the ball of the foot
    {-0.19, -0.89, -0.41},  // 11 right_foot
    {0.0, 0.17, 1.0},       // 12 neck: up
    {0.56, 0.22, 0.80},     // 13 left_collar: up and out
    {-0.56, 0.22, 0.80},    // 14 right_collar
    {0.0, -0.60, 0.80},     // 15 head: up and forward
    {0.94, 0.15, 0.32},     // 16 left_shoulder: out (T-pose)
    {-0.94, 0.15, 0.32},    // 17 right_shoulder
    {1.0, 0.10, -0.05},     // 18 left_elbow: upper arm, horizontal
    {-1.0, 0.10, -0.05},    // 19 right_elbow
    {1.0, 0.01, 0.03},      // 20 left_wrist: forearm, horizontal
    {-1.0, 0.01, 0.03},     // 21 right_wrist
    {0.98, 0.14, -0.10},    // 22 left_hand: wrist to the index finger base
    {-0.98, 0.14, -0.10},   // 23 right_hand
}};

constexpr std::array<double, kNumJoints> kLengths = {
    0.0,  0.115, 0.115, 0.115, 0.39, 0.39, 0.135, 0.405, 0.405, 0.06, 0.14, 0.14,
    0.21, 0.14,  0.14,  0.085, 0.10, 0.10, 0.26,  0.26,  0.26,  0.26, 0.09, 0.09};

}  // namespace

const std::array<Vec3, kNumJoints>& rest_bone_directions() {
  static const std::array<Vec3, kNumJoints> dirs = [] {
    std::array<Vec3, kNumJoints> d{};
    for (int j = 1; j < kNumJoints; ++j) d[j] = (1.0 / norm(kRawDirections[j])) * kRawDirections[j];
    return d;
  }();
  return dirs;
}

const std::array<double, kNumJoints>& default_bone_lengths() {
  return kLengths;
}

std::array<Vec3, kNumJoints> rest_offsets(const std::array<double, kNumJoints>& lengths) {
  const auto& dirs = rest_bone_directions();
  std::array<Vec3, kNumJoints> o{};
  for (int j = 1; j < kNumJoints; ++j) o[j] = lengths[j] * dirs[j];
  return o;
}

std::vector<double> rest_joints_from_lengths(const std::array<double, kNumJoints>& lengths) {
  const auto o = rest_offsets(lengths);
  std::vector<double> rest(kNumJoints * 3, 0.0);
  for (int j = 1; j < kNumJoints; ++j)
    for (int c = 0; c < 3; ++c) rest[3 * j + c] = rest[3 * kSmplParents[j] + c] + o[j][c];
  return rest;
}

std::array<double, kNumJoints> median_bone_lengths(const std::vector<double>& joints,
                                                   int n_frames) {
  if (n_frames < 1 || joints.size() != static_cast<size_t>(n_frames) * kNumJoints * 3)
    throw_invalid("median_bone_lengths: joints must be [T, 24, 3] with T >= 1");
  std::array<double, kNumJoints> out{};
  std::vector<double> len(static_cast<size_t>(n_frames));
  for (int j = 1; j < kNumJoints; ++j) {
    const int p = kSmplParents[j];
    for (int t = 0; t < n_frames; ++t) {
      const double* f = &joints[static_cast<size_t>(t) * kNumJoints * 3];
      len[t] =
          norm(Vec3{f[3 * j] - f[3 * p], f[3 * j + 1] - f[3 * p + 1], f[3 * j + 2] - f[3 * p + 2]});
    }
    const auto mid = len.begin() + n_frames / 2;
    std::nth_element(len.begin(), mid, len.end());
    double m = *mid;
    if (n_frames % 2 == 0) m = 0.5 * (m + *std::max_element(len.begin(), mid));
    out[j] = m;
  }
  // Scale for degenerate bones: the ratio of the motion's total bone length to the default's.
  double sum = 0, sum_default = 0;
  for (int j = 1; j < kNumJoints; ++j) sum += out[j], sum_default += kLengths[j];
  const double scale = sum > 1e-6 ? sum / sum_default : 1.0;
  for (int j = 1; j < kNumJoints; ++j)
    if (out[j] < 1e-6) out[j] = scale * kLengths[j];
  return out;
}

double max_bone_length_range(const std::vector<double>& joints, int n_frames) {
  if (n_frames < 0 || joints.size() != static_cast<size_t>(n_frames) * kNumJoints * 3)
    throw_invalid("max_bone_length_range: joints must be [T, 24, 3]");
  double worst = 0;
  for (int j = 1; j < kNumJoints; ++j) {
    const int p = kSmplParents[j];
    double lo = INFINITY, hi = 0;
    for (int t = 0; t < n_frames; ++t) {
      const double* f = &joints[static_cast<size_t>(t) * kNumJoints * 3];
      const double len =
          norm(Vec3{f[3 * j] - f[3 * p], f[3 * j + 1] - f[3 * p + 1], f[3 * j + 2] - f[3 * p + 2]});
      lo = std::min(lo, len);
      hi = std::max(hi, len);
    }
    if (n_frames > 0) worst = std::max(worst, hi - lo);
  }
  return worst;
}

}  // namespace stmc::motion
