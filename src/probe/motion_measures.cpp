#include "probe/motion_measures.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "motion/skeleton.h"

namespace stmc::probe {

namespace {

constexpr double kPi = 3.14159265358979323846;

Range clamp(const Motion& m, Range r) {
  r.f0 = std::clamp(r.f0, 0, m.n_frames);
  r.f1 = std::clamp(r.f1, r.f0, m.n_frames);
  return r;
}

double z(const Motion& m, int f, int j) {
  return joint(m, f, j)[2];
}

double hdist(const V3& a, const V3& b) {
  return std::hypot(a[0] - b[0], a[1] - b[1]);
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

constexpr std::array<int, 4> kFootJoints = {kLeftAnkle, kRightAnkle, kLeftFoot, kRightFoot};

double lowest_foot(const Motion& m, int f) {
  double lo = 1e9;
  for (int j : kFootJoints) lo = std::min(lo, z(m, f, j));
  return lo;
}

// Turning points of a signal with hysteresis: an extreme counts once the signal has moved more
// than `swing` away from it in the other direction (the first extreme only sets the direction).
int reversals(const std::vector<double>& s, double swing) {
  if (s.empty()) return 0;
  int count = 0, dir = 0;  // +1 rising, -1 falling, 0 not yet known
  double hi = s[0], lo = s[0];
  for (double v : s) {
    if (dir == 0) {
      hi = std::max(hi, v);
      lo = std::min(lo, v);
      if (hi - v > swing) {
        dir = -1;
        lo = v;
      } else if (v - lo > swing) {
        dir = 1;
        hi = v;
      }
    } else if (dir == 1) {
      if (v > hi) {
        hi = v;
      } else if (hi - v > swing) {
        ++count;
        dir = -1;
        lo = v;
      }
    } else {
      if (v < lo) {
        lo = v;
      } else if (v - lo > swing) {
        ++count;
        dir = 1;
        hi = v;
      }
    }
  }
  return count;
}

}  // namespace

V3 joint(const Motion& m, int frame, int j) {
  const size_t o = (static_cast<size_t>(frame) * kNumJoints + static_cast<size_t>(j)) * 3;
  return {m.joints[o], m.joints[o + 1], m.joints[o + 2]};
}

V3 facing(const Motion& m, int frame) {
  const V3 l = joint(m, frame, kLeftHip), r = joint(m, frame, kRightHip);
  // (l - r) x (0, 0, 1) = (dy, -dx, 0)
  const double fx = l[1] - r[1], fy = -(l[0] - r[0]);
  const double n = std::hypot(fx, fy);
  if (n < 1e-9) return {0, 0, 0};
  return {fx / n, fy / n, 0};
}

Range whole(const Motion& m) {
  return {0, m.n_frames};
}

Range seconds(const Motion& m, double s0, double s1) {
  return clamp(
      m, {static_cast<int>(std::lround(s0 * m.fps)), static_cast<int>(std::lround(s1 * m.fps))});
}

double forward_speed(const Motion& m, Range r) {
  r = clamp(m, r);
  if (r.f1 - r.f0 < 2) return 0;
  V3 f{0, 0, 0};
  for (int k = r.f0; k < std::min(r.f1, r.f0 + 5); ++k) {
    const V3 g = facing(m, k);
    f[0] += g[0];
    f[1] += g[1];
  }
  const double n = std::hypot(f[0], f[1]);
  if (n < 1e-9) return 0;
  const V3 a = joint(m, r.f0, kPelvis), b = joint(m, r.f1 - 1, kPelvis);
  const double d = ((b[0] - a[0]) * f[0] + (b[1] - a[1]) * f[1]) / n;
  return d / ((r.f1 - 1 - r.f0) / m.fps);
}

double horizontal_speed(const Motion& m, Range r) {
  r = clamp(m, r);
  const int w = std::max(1, static_cast<int>(std::lround(0.5 * m.fps)));
  if (r.f1 - r.f0 <= w) {
    if (r.f1 - r.f0 < 2) return 0;
    return hdist(joint(m, r.f1 - 1, kPelvis), joint(m, r.f0, kPelvis)) /
           ((r.f1 - 1 - r.f0) / m.fps);
  }
  double sum = 0;
  int n = 0;
  for (int k = r.f0; k + w < r.f1; ++k, ++n)
    sum += hdist(joint(m, k + w, kPelvis), joint(m, k, kPelvis)) / (w / m.fps);
  return sum / n;
}

double heading_change_deg(const Motion& m, Range r) {
  r = clamp(m, r);
  if (r.f1 - r.f0 < 2) return 0;
  double total = 0;
  V3 prev = facing(m, r.f0);
  for (int k = r.f0 + 1; k < r.f1; ++k) {
    const V3 cur = facing(m, k);
    const double cross = prev[0] * cur[1] - prev[1] * cur[0];
    const double dot = prev[0] * cur[0] + prev[1] * cur[1];
    total += std::atan2(cross, dot);
    prev = cur;
  }
  return total * 180.0 / kPi;
}

int foot_alternations(const Motion& m, Range r, double min_lead) {
  r = clamp(m, r);
  int count = 0, leader = 0;  // +1 left in front, -1 right
  for (int k = r.f0; k < r.f1; ++k) {
    const V3 f = facing(m, k), a = joint(m, k, kLeftAnkle), b = joint(m, k, kRightAnkle);
    const double lead = (a[0] - b[0]) * f[0] + (a[1] - b[1]) * f[1];
    const int now = lead > min_lead ? 1 : lead < -min_lead ? -1 : 0;
    if (now != 0 && now != leader) {
      if (leader != 0) ++count;
      leader = now;
    }
  }
  return count;
}

double fraction_above(const Motion& m, Range r, int a, int b, double margin) {
  r = clamp(m, r);
  if (r.f1 == r.f0) return 0;
  int n = 0;
  for (int k = r.f0; k < r.f1; ++k) n += z(m, k, a) > z(m, k, b) + margin;
  return static_cast<double>(n) / (r.f1 - r.f0);
}

int lateral_reversals(const Motion& m, Range r, int wrist, int shoulder, double min_swing) {
  r = clamp(m, r);
  std::vector<double> s;
  for (int k = r.f0; k < r.f1; ++k) {
    const V3 f = facing(m, k), w = joint(m, k, wrist), sh = joint(m, k, shoulder);
    // left axis = up x facing = (-fy, fx, 0)
    s.push_back((w[0] - sh[0]) * -f[1] + (w[1] - sh[1]) * f[0]);
  }
  return reversals(s, min_swing);
}

double min_height(const Motion& m, Range r, int j) {
  r = clamp(m, r);
  double lo = 1e9;
  for (int k = r.f0; k < r.f1; ++k) lo = std::min(lo, z(m, k, j));
  return r.f1 > r.f0 ? lo : 0;
}

DropReturn drop_and_return(const Motion& m, Range r, int j) {
  r = clamp(m, r);
  DropReturn d;
  if (r.f1 - r.f0 < 10) return d;
  auto rel = [&](int k) { return z(m, k, j); };
  double start = 0, end = 0;
  for (int k = 0; k < 5; ++k) {
    start += rel(r.f0 + k) / 5;
    end += rel(r.f1 - 1 - k) / 5;
  }
  double lo = start;
  for (int k = r.f0; k < r.f1; ++k) lo = std::min(lo, rel(k));
  d.drop = start - lo;
  d.final_drop = std::max(0.0, start - end);
  return d;
}

DropReturn drop_from_top(const Motion& m, Range r, int j, double lead_s) {
  r = clamp(m, r);
  DropReturn d;
  if (r.f1 - r.f0 < 10) return d;
  const int lead = std::clamp(static_cast<int>(std::lround(lead_s * m.fps)), 1, r.f1 - r.f0);
  double top = z(m, r.f0, j), lo = top, end = 0;
  for (int k = r.f0; k < r.f0 + lead; ++k) top = std::max(top, z(m, k, j));
  for (int k = r.f0; k < r.f1; ++k) lo = std::min(lo, z(m, k, j));
  for (int k = 0; k < 5; ++k) end += z(m, r.f1 - 1 - k, j) / 5;
  d.drop = top - lo;
  d.final_drop = std::max(0.0, top - end);
  return d;
}

double max_pelvis_excursion(const Motion& m, Range r) {
  r = clamp(m, r);
  double mx = 0;
  for (int k = r.f0; k < r.f1; ++k)
    mx = std::max(mx, hdist(joint(m, k, kPelvis), joint(m, r.f0, kPelvis)));
  return mx;
}

int airborne_frames(const Motion& m, Range r, double clearance) {
  r = clamp(m, r);
  std::vector<double> lows;
  for (int k = 0; k < m.n_frames; ++k) lows.push_back(lowest_foot(m, k));
  const double level = median(lows);
  int n = 0;
  for (int k = r.f0; k < r.f1; ++k) n += lows[static_cast<size_t>(k)] > level + clearance;
  return n;
}

double pelvis_rise(const Motion& m, Range r) {
  r = clamp(m, r);
  std::vector<double> h;
  for (int k = 0; k < m.n_frames; ++k) h.push_back(z(m, k, kPelvis));
  const double med = median(h);
  double mx = 0;
  for (int k = r.f0; k < r.f1; ++k) mx = std::max(mx, h[static_cast<size_t>(k)] - med);
  return mx;
}

double foot_skating(const Motion& m, double contact_height, int* contact_frames) {
  // The supporting foot: the lower of the two foot joints (toe bases); while it is below
  // contact_height at both ends of a frame step it should not slide.
  double sum = 0;
  int n = 0;
  for (int k = 0; k + 1 < m.n_frames; ++k) {
    const int j = z(m, k, kLeftFoot) <= z(m, k, kRightFoot) ? kLeftFoot : kRightFoot;
    if (z(m, k, j) >= contact_height || z(m, k + 1, j) >= contact_height) continue;
    sum += hdist(joint(m, k + 1, j), joint(m, k, j)) * m.fps;
    ++n;
  }
  if (contact_frames != nullptr) *contact_frames = n;
  return n > 0 ? sum / n : 0;
}

double bone_length_drift(const Motion& m) {
  if (m.n_frames < 2) return 0;
  double total = 0;
  int bones = 0;
  std::vector<double> len(static_cast<size_t>(m.n_frames));
  for (int j = 1; j < kNumBodyJoints; ++j) {
    const int p = motion::kSmplParents[static_cast<size_t>(j)];
    double mean = 0;
    for (int k = 0; k < m.n_frames; ++k) {
      const V3 a = joint(m, k, j), b = joint(m, k, p);
      len[static_cast<size_t>(k)] =
          std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                    (a[2] - b[2]) * (a[2] - b[2]));
      mean += len[static_cast<size_t>(k)] / m.n_frames;
    }
    double var = 0;  // two passes: no cancellation for constant lengths
    for (double l : len) var += (l - mean) * (l - mean) / m.n_frames;
    if (mean > 1e-6) {
      total += std::sqrt(var) / mean;
      ++bones;
    }
  }
  return bones > 0 ? total / bones : 0;
}

Penetration floor_penetration(const Motion& m, double tolerance) {
  Penetration p;
  if (m.n_frames == 0) return p;
  int n = 0;
  for (int k = 0; k < m.n_frames; ++k) {
    const double lo = lowest_foot(m, k);
    p.max_depth = std::max(p.max_depth, -lo);
    n += lo < -tolerance;
  }
  p.fraction = static_cast<double>(n) / m.n_frames;
  return p;
}

double foot_above_other_knee(const Motion& m, Range r) {
  r = clamp(m, r);
  double best = -1e9;
  for (int k = r.f0; k < r.f1; ++k) {
    const double lf = std::max(z(m, k, kLeftAnkle), z(m, k, kLeftFoot));
    const double rf = std::max(z(m, k, kRightAnkle), z(m, k, kRightFoot));
    best = std::max({best, lf - z(m, k, kRightKnee), rf - z(m, k, kLeftKnee)});
  }
  return r.f1 > r.f0 ? best : 0.0;
}

Reach forward_reach(const Motion& m, Range r) {
  r = clamp(m, r);
  Reach best;
  best.peak = -1e9;
  if (r.f1 - r.f0 < 5) return Reach{};
  for (int side = 0; side < 2; ++side) {
    const int w = side ? kRightWrist : kLeftWrist, sh = side ? kRightShoulder : kLeftShoulder;
    auto ahead = [&](int k) {
      const V3 f = facing(m, k), a = joint(m, k, w), b = joint(m, k, sh);
      return (a[0] - b[0]) * f[0] + (a[1] - b[1]) * f[1];
    };
    Reach c;
    c.wrist = w;
    c.peak = -1e9;
    for (int k = r.f0; k < r.f1; ++k) c.peak = std::max(c.peak, ahead(k));
    for (int k = 0; k < 5; ++k) c.final += ahead(r.f1 - 1 - k) / 5;
    if (c.peak > best.peak) best = c;
  }
  return best;
}

int wrist_meetings(const Motion& m, Range r, double meet, double open) {
  r = clamp(m, r);
  int n = 0;
  bool closed = false;
  for (int k = r.f0; k < r.f1; ++k) {
    const V3 a = joint(m, k, kLeftWrist), b = joint(m, k, kRightWrist);
    const double d = std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                               (a[2] - b[2]) * (a[2] - b[2]));
    if (!closed && d < meet) {
      closed = true;
      ++n;
    } else if (closed && d > open) {
      closed = false;
    }
  }
  return n;
}

int jumping_jack_cycles(const Motion& m, Range r, double feet_apart) {
  r = clamp(m, r);
  int n = 0;
  bool opened = false;
  for (int k = r.f0; k < r.f1; ++k) {
    const double head = z(m, k, kHead);
    const bool up = z(m, k, kLeftWrist) > head && z(m, k, kRightWrist) > head;
    const bool down = z(m, k, kLeftWrist) < z(m, k, kLeftShoulder) &&
                      z(m, k, kRightWrist) < z(m, k, kRightShoulder);
    const bool apart = hdist(joint(m, k, kLeftAnkle), joint(m, k, kRightAnkle)) > feet_apart;
    if (!opened && up && apart) {
      opened = true;
    } else if (opened && down) {
      opened = false;
      ++n;
    }
  }
  return n;
}

double wrist_below_knee(const Motion& m, Range r) {
  r = clamp(m, r);
  double best = 1e9;
  for (int k = r.f0; k < r.f1; ++k) {
    const double knee = 0.5 * (z(m, k, kLeftKnee) + z(m, k, kRightKnee));
    best = std::min(best, std::min(z(m, k, kLeftWrist), z(m, k, kRightWrist)) - knee);
  }
  return r.f1 > r.f0 ? best : 0.0;
}

double throw_release_speed(const Motion& m, Range r) {
  r = clamp(m, r);
  double best = 0;
  for (int side = 0; side < 2; ++side) {
    const int w = side ? kRightWrist : kLeftWrist, sh = side ? kRightShoulder : kLeftShoulder;
    bool wound = false;
    for (int k = r.f0; k + 1 < r.f1; ++k) {
      wound = wound || z(m, k, w) > z(m, k, sh);
      if (!wound) continue;
      const V3 f = facing(m, k), a = joint(m, k, w), b = joint(m, k + 1, w);
      best = std::max(best, ((b[0] - a[0]) * f[0] + (b[1] - a[1]) * f[1]) * m.fps);
    }
  }
  return best;
}

double pointing_seconds(const Motion& m, Range r) {
  r = clamp(m, r);
  int best = 0;
  for (int side = 0; side < 2; ++side) {
    const int w = side ? kRightWrist : kLeftWrist, e = side ? kRightElbow : kLeftElbow;
    const int sh = side ? kRightShoulder : kLeftShoulder;
    auto dist = [&](int k, int a, int b) {
      const V3 p = joint(m, k, a), q = joint(m, k, b);
      return std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                       (p[2] - q[2]) * (p[2] - q[2]));
    };
    int run = 0;
    for (int k = r.f0; k < r.f1; ++k) {
      const double arm = dist(k, sh, e) + dist(k, e, w);
      const double dz = z(m, k, w) - z(m, k, sh);
      const bool ok = arm > 0 && dist(k, sh, w) >= 0.85 * arm && dz >= -0.35 && dz <= 0.30;
      run = ok ? run + 1 : 0;
      best = std::max(best, run);
    }
  }
  return m.fps > 0 ? best / m.fps : 0.0;
}

}  // namespace stmc::probe
