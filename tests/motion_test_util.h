// Synthetic SMPL motions for the motion-representation tests: our own symmetric rest skeleton,
// smooth random body poses, a chosen heading curve, FK for the joints. Header-only (the test
// CMake globs *_test.cpp only).
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "motion/kinematics.h"
#include "motion/rotation.h"
#include "stmc/motion.h"

namespace stmc::test {

// A left/right-symmetric T-pose skeleton, Z-up, facing -Y, left = +X (absolute rest joints
// [24, 3], m). Rough adult proportions; the numbers are ours.
inline std::vector<double> symmetric_rest_skeleton() {
  // Right-side joints are the mirrors (x -> -x) of the left-side ones.
  const double pelvis_z = 0.93;
  std::vector<double> r(kNumJoints * 3, 0.0);
  auto set = [&](int j, double x, double y, double z) {
    r[j * 3] = x;
    r[j * 3 + 1] = y;
    r[j * 3 + 2] = z;
  };
  set(0, 0.0, 0.0, pelvis_z);
  set(1, 0.07, 0.01, pelvis_z - 0.09);
  set(2, -0.07, 0.01, pelvis_z - 0.09);
  set(3, 0.0, 0.02, pelvis_z + 0.11);
  set(4, 0.10, 0.0, pelvis_z - 0.46);
  set(5, -0.10, 0.0, pelvis_z - 0.46);
  set(6, 0.0, 0.01, pelvis_z + 0.25);
  set(7, 0.09, 0.04, pelvis_z - 0.86);
  set(8, -0.09, 0.04, pelvis_z - 0.86);
  set(9, 0.0, 0.0, pelvis_z + 0.31);
  set(10, 0.11, -0.08, pelvis_z - 0.91);
  set(11, -0.11, -0.08, pelvis_z - 0.91);
  set(12, 0.0, 0.02, pelvis_z + 0.52);
  set(13, 0.08, 0.0, pelvis_z + 0.43);
  set(14, -0.08, 0.0, pelvis_z + 0.43);
  set(15, 0.0, -0.03, pelvis_z + 0.62);
  set(16, 0.17, 0.01, pelvis_z + 0.45);
  set(17, -0.17, 0.01, pelvis_z + 0.45);
  set(18, 0.43, 0.02, pelvis_z + 0.43);
  set(19, -0.43, 0.02, pelvis_z + 0.43);
  set(20, 0.68, 0.01, pelvis_z + 0.44);
  set(21, -0.68, 0.01, pelvis_z + 0.44);
  set(22, 0.78, 0.0, pelvis_z + 0.43);
  set(23, -0.78, 0.0, pelvis_z + 0.43);
  return r;
}

struct SynthMotion {
  int n_frames = 0;
  std::vector<double> poses;    // [T, 22, 3]
  std::vector<double> trans;    // [T, 3] SMPL-style root translation
  std::vector<double> joints;   // [T, 24, 3]
  std::vector<double> heading;  // [T] the true (unwrapped) heading (rad)
};

// heading(t) gives the heading of frame t; pitch/roll and body poses are smooth random curves,
// the root walks along the heading.
inline SynthMotion synth_motion(int n_frames, unsigned seed,
                                const std::function<double(int)>& heading,
                                const std::vector<double>& rest = symmetric_rest_skeleton()) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  SynthMotion m;
  m.n_frames = n_frames;
  m.poses.assign(static_cast<size_t>(n_frames) * kNumBodyJoints * 3, 0.0);
  m.trans.assign(static_cast<size_t>(n_frames) * 3, 0.0);
  m.heading.resize(n_frames);
  std::vector<double> amp(kNumBodyJoints * 3), freq(kNumBodyJoints * 3), phase(kNumBodyJoints * 3);
  for (size_t i = 0; i < amp.size(); ++i) {
    amp[i] = 0.4 * u(rng);
    freq[i] = 0.05 + 0.1 * std::abs(u(rng));
    phase[i] = 3.0 * u(rng);
  }
  const double pitch_amp = 0.15 * u(rng), roll_amp = 0.15 * u(rng);
  double x = 2.0 * u(rng), y = 2.0 * u(rng);
  for (int t = 0; t < n_frames; ++t) {
    double* p = m.poses.data() + static_cast<size_t>(t) * kNumBodyJoints * 3;
    for (int i = 3; i < kNumBodyJoints * 3; ++i) p[i] = amp[i] * std::sin(freq[i] * t + phase[i]);
    m.heading[t] = heading(t);
    const motion::Mat3 r0 = motion::rot_z(m.heading[t]) *
                            motion::rot_y(pitch_amp * std::sin(0.07 * t)) *
                            motion::rot_x(roll_amp * std::cos(0.05 * t));
    const motion::Vec3 aa = motion::matrix_to_axis_angle(r0);
    std::copy(aa.begin(), aa.end(), p);
    // Walk "forward" (-Y in the body frame) at ~1 m/s (0.05 m/frame) with a little sway.
    x += 0.05 * std::sin(m.heading[t]);
    y += -0.05 * std::cos(m.heading[t]);
    m.trans[t * 3] = x + 0.02 * std::sin(0.3 * t);
    m.trans[t * 3 + 1] = y;
    m.trans[t * 3 + 2] = 0.03 * std::sin(0.6 * t);
  }
  m.joints = motion::forward_kinematics(m.poses, m.trans, rest, n_frames);
  return m;
}

inline double max_abs_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double e = a.size() == b.size() ? 0.0 : INFINITY;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) e = std::max(e, std::abs(a[i] - b[i]));
  return e;
}

// Max element difference of the rotation matrices of two [N, 3] axis-angle arrays.
inline double max_rotation_diff(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return INFINITY;
  double e = 0.0;
  for (size_t i = 0; i + 2 < a.size(); i += 3) {
    const auto ra = motion::axis_angle_to_matrix({a[i], a[i + 1], a[i + 2]});
    const auto rb = motion::axis_angle_to_matrix({b[i], b[i + 1], b[i + 2]});
    for (int k = 0; k < 9; ++k) e = std::max(e, std::abs(ra.m[k] - rb.m[k]));
  }
  return e;
}

}  // namespace stmc::test
