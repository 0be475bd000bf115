#include "eval/motion_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "stmc/error.h"

namespace stmc::eval {
namespace {

constexpr int kFootJoints[2] = {10, 11};  // SMPL left_foot, right_foot (toe base)

void check_view(const JointsView& v, const char* what) {
  if (v.data == nullptr || v.n_frames < 0 || v.n_joints < kMetricJoints)
    throw_invalid(std::string(what) +
                  ": joints must be [T, J >= 22, 3] (got J = " + std::to_string(v.n_joints) + ")");
}

double norm3(double x, double y, double z) {
  return std::sqrt(x * x + y * y + z * z);
}

}  // namespace

std::vector<int> interior_boundaries(const std::vector<std::pair<int, int>>& intervals,
                                     int n_frames) {
  std::vector<int> pts;
  for (const auto& [s, e] : intervals) {
    if (s > 0 && s < n_frames) pts.push_back(s);
    if (e > 0 && e < n_frames) pts.push_back(e);
  }
  std::sort(pts.begin(), pts.end());
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  return pts;
}

std::vector<int> quarter_points(int n_frames) {
  std::vector<int> pts;
  for (int k = 1; k <= 3; ++k) {
    const int p = k * n_frames / 4;
    if (p > 0 && p < n_frames) pts.push_back(p);
  }
  return pts;
}

double transition_distance_at(const JointsView& v, int p) {
  check_view(v, "transition distance");
  if (p < 1 || p >= v.n_frames)
    throw_invalid("transition distance: point " + std::to_string(p) + " outside [1, " +
                  std::to_string(v.n_frames) + ")");
  const double* r1 = v.at(p, 0);
  const double* r0 = v.at(p - 1, 0);
  double sum = 0;
  for (int j = 0; j < kMetricJoints; ++j) {
    const double* a = v.at(p, j);
    const double* b = v.at(p - 1, j);
    sum += norm3((a[0] - r1[0]) - (b[0] - r0[0]), (a[1] - r1[1]) - (b[1] - r0[1]),
                 (a[2] - r1[2]) - (b[2] - r0[2]));
  }
  return 100.0 * sum / kMetricJoints;
}

double transition_distance(const JointsView& v, const std::vector<int>& points) {
  if (points.empty()) return std::numeric_limits<double>::quiet_NaN();
  double sum = 0;
  for (int p : points) sum += transition_distance_at(v, p);
  return sum / static_cast<double>(points.size());
}

FootSkating foot_skating(const JointsView& v, double fps, double contact_height,
                         double slide_speed) {
  check_view(v, "foot skating");
  FootSkating out;
  if (v.n_frames < 2) {
    out.speed_cm_s = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  double floor = std::numeric_limits<double>::infinity();
  for (int t = 0; t < v.n_frames; ++t)
    for (int j = 0; j < kMetricJoints; ++j) floor = std::min(floor, v.at(t, j)[2]);
  double speed_sum = 0;
  int sliding = 0;
  for (int foot : kFootJoints) {
    for (int t = 1; t < v.n_frames; ++t) {
      const double* a = v.at(t, foot);
      const double* b = v.at(t - 1, foot);
      if (a[2] - floor > contact_height || b[2] - floor > contact_height) continue;
      const double speed = std::hypot(a[0] - b[0], a[1] - b[1]) * fps;  // m/s
      speed_sum += speed;
      sliding += speed > slide_speed ? 1 : 0;
      ++out.contact_pairs;
    }
  }
  if (out.contact_pairs == 0) {
    out.speed_cm_s = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  out.speed_cm_s = 100.0 * speed_sum / out.contact_pairs;
  out.sliding_ratio = static_cast<double>(sliding) / out.contact_pairs;
  return out;
}

FloorPenetration floor_penetration(const JointsView& v, double floor_z) {
  FloorPenetration out;
  if (v.n_frames < 1) return out;
  double sum = 0;
  for (int t = 0; t < v.n_frames; ++t) {
    double lo = std::numeric_limits<double>::infinity();
    for (int j = 0; j < v.n_joints; ++j) lo = std::min(lo, v.at(t, j)[2]);
    const double depth = 100 * std::max(0.0, floor_z - lo);
    out.deepest_cm = std::max(out.deepest_cm, depth);
    sum += depth;
  }
  out.mean_cm = sum / v.n_frames;
  return out;
}

double seam_peak_jerk(const JointsView& v, const std::vector<int>& points, double fps, int window) {
  check_view(v, "seam jerk");
  if (points.empty() || v.n_frames < 4) return std::numeric_limits<double>::quiet_NaN();
  const double scale = fps * fps * fps;
  auto jerk_at = [&](int t) {  // mean over joints of ‖third difference‖ (m/s³)
    double sum = 0;
    for (int j = 0; j < kMetricJoints; ++j) {
      const double* a = v.at(t, j);
      const double* b = v.at(t - 1, j);
      const double* c = v.at(t - 2, j);
      const double* d = v.at(t - 3, j);
      sum += norm3(a[0] - 3 * b[0] + 3 * c[0] - d[0], a[1] - 3 * b[1] + 3 * c[1] - d[1],
                   a[2] - 3 * b[2] + 3 * c[2] - d[2]);
    }
    return scale * sum / kMetricJoints;
  };
  double total = 0;
  for (int p : points) {
    const int lo = std::max(3, p - window);
    const int hi = std::min(v.n_frames - 1, p + window + 2);
    double peak = 0;
    for (int t = lo; t <= hi; ++t) peak = std::max(peak, jerk_at(t));
    total += peak;
  }
  return total / static_cast<double>(points.size());
}

}  // namespace stmc::eval
