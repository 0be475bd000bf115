#include "render/camera.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "stmc/error.h"
#include "stmc/motion.h"

namespace stmc::render {

// Vec3 is a std::array, so its operators (motion/rotation.h) are not found by ADL.
using motion::operator+;
using motion::operator-;
using motion::operator*;

namespace {

motion::Vec3 normalized(const motion::Vec3& v) {
  const double n = motion::norm(v);
  return n > 0 ? (1.0 / n) * v : v;
}

}  // namespace

double Camera::auto_distance(const motion::Vec3& lo, const motion::Vec3& hi) {
  // Far enough for a mild perspective whatever the size of the motion.
  return 1.2 * std::max(motion::norm(hi - lo), 0.5) + 2.5;
}

Camera Camera::aimed(const motion::Vec3& lo, const motion::Vec3& hi, const CameraOptions& o) {
  const motion::Vec3 centre = 0.5 * (lo + hi);
  const double az = o.azimuth_deg * M_PI / 180, el = o.elevation_deg * M_PI / 180;
  // Unit vector from the target to the eye: front is -Y, azimuth turns it towards +X.
  const motion::Vec3 back = {std::cos(el) * std::sin(az), -std::cos(el) * std::cos(az),
                             std::sin(el)};
  Camera c;
  c.eye_ = centre + (o.distance_m > 0 ? o.distance_m : auto_distance(lo, hi)) * back;
  c.forward_ = normalized(centre - c.eye_);
  c.right_ = normalized(motion::cross(c.forward_, {0, 0, 1}));
  c.up_ = motion::cross(c.right_, c.forward_);
  return c;
}

void Camera::fit(const std::vector<motion::Vec3>& points, const Rect& viewport, double margin,
                 double focal_px) {
  if (!(viewport.w > 0 && viewport.h > 0)) throw_internal("Camera: empty viewport");
  // Zoom and centre from the projections with a unit focal length.
  double x0 = std::numeric_limits<double>::max(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const auto& p : points) {
    const motion::Vec3 q = to_camera(p);
    if (q[2] <= 1e-6) continue;
    x0 = std::min(x0, q[0] / q[2]);
    x1 = std::max(x1, q[0] / q[2]);
    y0 = std::min(y0, q[1] / q[2]);
    y1 = std::max(y1, q[1] / q[2]);
  }
  if (x1 < x0) x0 = x1 = y0 = y1 = 0;
  const double free_w = viewport.w * (1 - 2 * margin), free_h = viewport.h * (1 - 2 * margin);
  focal_px_ = focal_px > 0
                  ? focal_px
                  : std::min(free_w / std::max(x1 - x0, 1e-3), free_h / std::max(y1 - y0, 1e-3));
  cx_ = viewport.x + 0.5 * viewport.w - focal_px_ * 0.5 * (x0 + x1);
  cy_ = viewport.y + 0.5 * viewport.h + focal_px_ * 0.5 * (y0 + y1);
}

Camera Camera::frame_box(const motion::Vec3& lo, const motion::Vec3& hi, const Rect& viewport,
                         const CameraOptions& o) {
  Camera c = aimed(lo, hi, o);
  std::vector<motion::Vec3> corners;
  for (int k = 0; k < 8; ++k)
    corners.push_back({(k & 1) ? hi[0] : lo[0], (k & 2) ? hi[1] : lo[1], (k & 4) ? hi[2] : lo[2]});
  c.fit(corners, viewport, o.margin, 0);
  return c;
}

Camera Camera::frame_points(const std::vector<motion::Vec3>& points, const motion::Vec3& lo,
                            const motion::Vec3& hi, const Rect& viewport, const CameraOptions& o) {
  Camera c = aimed(lo, hi, o);
  c.fit(points, viewport, o.margin, o.focal_px);
  return c;
}

motion::Vec3 Camera::to_camera(const motion::Vec3& p) const {
  const motion::Vec3 d = p - eye_;
  return {motion::dot(d, right_), motion::dot(d, up_), motion::dot(d, forward_)};
}

bool Camera::project(const motion::Vec3& p, double* px, double* py) const {
  const motion::Vec3 q = to_camera(p);
  if (q[2] <= 1e-6) return false;
  *px = cx_ + focal_px_ * q[0] / q[2];
  *py = cy_ - focal_px_ * q[1] / q[2];
  return true;
}

void motion_extent(const std::vector<double>& joints, int n_frames, double pad_m, motion::Vec3* lo,
                   motion::Vec3* hi, bool grow) {
  if (!grow) {
    *lo = {std::numeric_limits<double>::max(), std::numeric_limits<double>::max(), 0.0};
    *hi = {-std::numeric_limits<double>::max(), -std::numeric_limits<double>::max(), 0.0};
  }
  const size_t n = static_cast<size_t>(n_frames) * kNumJoints;
  for (size_t i = 0; i < n && 3 * i + 2 < joints.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const double v = joints[3 * i + static_cast<size_t>(k)];
      const double padded_lo = k < 2 ? v - pad_m : v, padded_hi = k < 2 ? v + pad_m : v;
      (*lo)[k] = std::min((*lo)[k], padded_lo);
      (*hi)[k] = std::max((*hi)[k], padded_hi);
    }
  }
  // The floor is always in view; a figure lying down still gets some height.
  (*lo)[2] = std::min((*lo)[2], 0.0);
  (*hi)[2] = std::max((*hi)[2], 0.5);
}

}  // namespace stmc::render
