#include <cmath>
#include <string>

#include "stmc/error.h"
#include "stmc/motion.h"

namespace stmc {

namespace {
void check_array(const char* name, const std::vector<double>& v, size_t expected) {
  if (v.size() != expected)
    throw_invalid(std::string("motion: array '") + name + "' has " + std::to_string(v.size()) +
                  " values, expected " + std::to_string(expected));
  for (size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      throw_invalid(std::string("motion: array '") + name + "' has a non-finite value at index " +
                    std::to_string(i));
}
}  // namespace

void Motion::validate() const {
  if (n_frames < 1) throw_invalid("motion: n_frames must be at least 1");
  if (!(fps > 0) || !std::isfinite(fps)) throw_invalid("motion: fps must be a positive number");
  const auto t = static_cast<size_t>(n_frames);
  check_array("poses", poses, t * kNumBodyJoints * 3);
  check_array("trans", trans, t * 3);
  check_array("joints", joints, t * kNumJoints * 3);
}

}  // namespace stmc
