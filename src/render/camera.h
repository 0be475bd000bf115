// The fixed camera of `stmc render`: a perspective 3/4 view (in front of the figure's start
// facing, to its left, looking slightly down) whose zoom and centre are chosen so that the
// whole motion's extent, floor included, fits the panel. Our frame: Z up, metres, the figure
// starts facing -Y with its left at +X (stmc/motion.h).
#pragma once

#include <vector>

#include "motion/rotation.h"

namespace stmc::render {

// A rectangle in pixels; y grows downwards (image rows).
struct Rect {
  double x = 0, y = 0, w = 0, h = 0;
};

struct CameraOptions {
  double azimuth_deg = 35;    // about +Z from the front (-Y) towards the figure's left (+X)
  double elevation_deg = 18;  // above the horizon
  double margin = 0.06;       // fraction of the panel left free on each side
  double distance_m = 0;      // eye to the box centre; 0: from the box size (mild perspective)
  double focal_px = 0;        // frame_points: this zoom instead of the fitted one (0: fit)
};

class Camera {
 public:
  // Frames the axis-aligned box [lo, hi] (m) in `viewport`. The box is usually
  // motion_extent() of every motion drawn with this camera, so the panels compare.
  static Camera frame_box(const motion::Vec3& lo, const motion::Vec3& hi, const Rect& viewport,
                          const CameraOptions& options = {});
  // The same view direction and distance as frame_box(lo, hi), but zoomed and centred so that
  // `points` (e.g. every joint of every frame and their floor shadows) fill the viewport: the
  // box's empty top corners waste no pixels. With options.focal_px the zoom is given and only
  // the centre is fitted (side-by-side panels at one scale).
  static Camera frame_points(const std::vector<motion::Vec3>& points, const motion::Vec3& lo,
                             const motion::Vec3& hi, const Rect& viewport,
                             const CameraOptions& options = {});

  // The point in camera coordinates: x right, y up, z depth along the view direction (m).
  motion::Vec3 to_camera(const motion::Vec3& p) const;
  // Pixel position of a world point; false when it is behind the camera.
  bool project(const motion::Vec3& p, double* px, double* py) const;
  // Pixels per metre of a length at camera depth `depth_m`.
  double pixels_per_metre(double depth_m) const { return focal_px_ / depth_m; }
  double focal_px() const { return focal_px_; }
  // The eye distance frame_box/frame_points use for the box [lo, hi] (m).
  static double auto_distance(const motion::Vec3& lo, const motion::Vec3& hi);

 private:
  static Camera aimed(const motion::Vec3& lo, const motion::Vec3& hi, const CameraOptions& o);
  void fit(const std::vector<motion::Vec3>& points, const Rect& viewport, double margin,
           double focal_px);

  motion::Vec3 eye_{}, right_{}, up_{}, forward_{};
  double focal_px_ = 1, cx_ = 0, cy_ = 0;
};

// The box (m) holding every joint of every frame of `joints` ([n_frames, 24, 3]), grown to the
// floor (z = 0) and by `pad_m` horizontally for the shadow and the grid. Accumulates into
// [lo, hi] when `grow` is set (several motions under one camera).
void motion_extent(const std::vector<double>& joints, int n_frames, double pad_m, motion::Vec3* lo,
                   motion::Vec3* hi, bool grow = false);

}  // namespace stmc::render
