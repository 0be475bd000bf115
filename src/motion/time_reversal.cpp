#include "motion/time_reversal.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "stmc/error.h"

namespace stmc::motion {

namespace {

std::vector<double> reverse_frames(const std::vector<double>& in, int n_frames) {
  const size_t per = in.size() / static_cast<size_t>(n_frames);
  std::vector<double> out(in.size());
  for (int t = 0; t < n_frames; ++t) {
    const size_t src = static_cast<size_t>(n_frames - 1 - t) * per;
    std::copy(in.begin() + static_cast<std::ptrdiff_t>(src),
              in.begin() + static_cast<std::ptrdiff_t>(src + per),
              out.begin() + static_cast<std::ptrdiff_t>(static_cast<size_t>(t) * per));
  }
  return out;
}

std::vector<double> hold_frames(const std::vector<double>& in, int n_frames, int before,
                                int after) {
  const size_t per = in.size() / static_cast<size_t>(n_frames);
  std::vector<double> out;
  out.reserve(per * static_cast<size_t>(n_frames + before + after));
  for (int i = 0; i < before; ++i)
    out.insert(out.end(), in.begin(), in.begin() + static_cast<std::ptrdiff_t>(per));
  out.insert(out.end(), in.begin(), in.end());
  for (int i = 0; i < after; ++i)
    out.insert(out.end(), in.end() - static_cast<std::ptrdiff_t>(per), in.end());
  return out;
}

}  // namespace

Motion reverse_motion(const Motion& motion) {
  motion.validate();
  Motion out;
  out.fps = motion.fps;
  out.n_frames = motion.n_frames;
  out.poses = reverse_frames(motion.poses, motion.n_frames);
  out.trans = reverse_frames(motion.trans, motion.n_frames);
  out.joints = reverse_frames(motion.joints, motion.n_frames);
  return out;
}

Motion hold_ends(const Motion& motion, int before, int after) {
  motion.validate();
  if (before < 0 || after < 0)
    throw_invalid("hold_ends: the frames to hold must be >= 0 (got " + std::to_string(before) +
                  ", " + std::to_string(after) + ")");
  Motion out;
  out.fps = motion.fps;
  out.n_frames = motion.n_frames + before + after;
  out.poses = hold_frames(motion.poses, motion.n_frames, before, after);
  out.trans = hold_frames(motion.trans, motion.n_frames, before, after);
  out.joints = hold_frames(motion.joints, motion.n_frames, before, after);
  return out;
}

double mean_joint_speed(const Motion& motion, int a, int b) {
  motion.validate();
  if (a < 0 || b < 0 || a >= motion.n_frames || b >= motion.n_frames)
    throw_invalid("mean_joint_speed: frames " + std::to_string(a) + ", " + std::to_string(b) +
                  " are outside the motion's " + std::to_string(motion.n_frames));
  double s = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    const double* p = &motion.joints[(static_cast<size_t>(a) * kNumJoints + j) * 3];
    const double* q = &motion.joints[(static_cast<size_t>(b) * kNumJoints + j) * 3];
    s += std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                   (p[2] - q[2]) * (p[2] - q[2]));
  }
  return s / kNumJoints * motion.fps;
}

}  // namespace stmc::motion
