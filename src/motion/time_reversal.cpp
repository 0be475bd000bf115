#include "motion/time_reversal.h"

#include <algorithm>
#include <cstddef>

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

}  // namespace stmc::motion
