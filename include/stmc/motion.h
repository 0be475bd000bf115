// A decoded motion: what the engine returns and what every exporter takes.
// Axes: Z-up, metres (the reference's frame); rotations in radians.
#pragma once

#include <string>
#include <vector>

namespace stmc {

inline constexpr int kNumBodyJoints = 22;  // SMPL body joints with a rotation
inline constexpr int kNumJoints = 24;      // + left hand (22) and right hand (23), position only

struct Motion {
  double fps = 20.0;
  int n_frames = 0;
  // [T, 22, 3] axis-angle per joint; joint 0 is the global orientation (world, Z-up).
  std::vector<double> poses;
  // [T, 3] pelvis position (m). As in the reference decoder this is the pelvis, not SMPL transl.
  std::vector<double> trans;
  // [T, 24, 3] joint positions (m).
  std::vector<double> joints;

  // Throws Error(kInvalidInput) naming the array when sizes do not match n_frames or a value is
  // not finite.
  void validate() const;
};

}  // namespace stmc
