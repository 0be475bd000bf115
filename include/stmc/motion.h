// A decoded motion: what the engine returns and what every exporter takes.
// Axes: Z-up, metres (the reference's frame); rotations in radians.
#pragma once

#include <string>
#include <vector>

namespace stmc {

inline constexpr int kNumBodyJoints = 22;  // SMPL body joints with a rotation
inline constexpr int kNumJoints = 24;      // + left hand (22) and right hand (23), position only
// Bounds every motion keeps (read, generated or written; docs/reliability.md), so that what one
// writer writes every reader takes back: frame rate, positions in metres, rotations in radians.
inline constexpr double kMaxMotionFps = 1000.0;
inline constexpr double kMaxMotionCoordinate = 1e6;
inline constexpr double kMaxMotionAngle = 1e6;
inline constexpr int kMaxMotionFrames = 10000000;

struct Motion {
  double fps = 20.0;
  int n_frames = 0;
  // [T, 22, 3] axis-angle per joint; joint 0 is the global orientation (world, Z-up).
  std::vector<double> poses;
  // [T, 3] pelvis position (m). As in the reference decoder this is the pelvis, not SMPL transl.
  std::vector<double> trans;
  // [T, 24, 3] joint positions (m).
  std::vector<double> joints;

  // Throws Error(kInvalidInput) naming the array when sizes do not match n_frames, a value is
  // not finite or beyond the bounds above (the index of the first such value).
  void validate() const;
};

}  // namespace stmc
