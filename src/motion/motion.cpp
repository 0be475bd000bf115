#include <cmath>
#include <cstdio>
#include <string>

#include "stmc/error.h"
#include "stmc/motion.h"

namespace stmc {

namespace {
void check_array(const char* name, const std::vector<double>& v, size_t expected, double bound,
                 const char* unit) {
  if (v.size() != expected)
    throw_invalid(std::string("motion: array '") + name + "' has " + std::to_string(v.size()) +
                  " values, expected " + std::to_string(expected));
  for (size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i]))
      throw_invalid(std::string("motion: array '") + name + "' has a non-finite value at index " +
                    std::to_string(i));
    if (std::fabs(v[i]) > bound) {
      char buf[160];
      std::snprintf(buf, sizeof buf,
                    "motion: array '%s' has the value %g at index %zu, beyond "
                    "the %g %s allowed",
                    name, v[i], i, bound, unit);
      throw_invalid(buf);
    }
  }
}
}  // namespace

void Motion::validate() const {
  if (n_frames < 1) throw_invalid("motion: n_frames must be at least 1");
  if (n_frames > kMaxMotionFrames)
    throw_invalid("motion: n_frames " + std::to_string(n_frames) + " is more than the " +
                  std::to_string(kMaxMotionFrames) + " allowed");
  if (!(fps > 0) || !std::isfinite(fps) || fps > kMaxMotionFps)
    throw_invalid("motion: fps must be a positive number of at most 1000, not " +
                  std::to_string(fps));
  const auto t = static_cast<size_t>(n_frames);
  check_array("poses", poses, t * kNumBodyJoints * 3, kMaxMotionAngle, "radians");
  check_array("trans", trans, t * 3, kMaxMotionCoordinate, "m");
  check_array("joints", joints, t * kNumJoints * 3, kMaxMotionCoordinate, "m");
}

}  // namespace stmc
