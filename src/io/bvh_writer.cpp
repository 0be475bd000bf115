#include "io/bvh_writer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "core/file_util.h"
#include "motion/pose_fit.h"
#include "motion/skeleton.h"

namespace stmc::io {

using motion::Mat3;
using motion::Vec3;
using motion::operator*;

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;
constexpr const char* kEulerOrder = "ZXY";  // R = Rz Rx Ry, as in the CHANNELS lines
constexpr double kToeLength = 0.05;         // m, End Site of the feet
constexpr double kHeadTop = 0.12;           // m, End Site of the head

// C maps our frame to BVH's: C v = (x, z, -y).
const Mat3& axes() {
  static const Mat3 c = [] {
    Mat3 m;
    m.m = {1, 0, 0, 0, 0, 1, 0, -1, 0};
    return m;
  }();
  return c;
}

void append_fmt(std::string& s, const char* fmt, double v) {
  char buf[64];
  const int n = std::snprintf(buf, sizeof buf, fmt, v == 0 ? 0.0 : v);  // no "-0.0000"
  s.append(buf, static_cast<size_t>(n));
}

void append_vec(std::string& s, const Vec3& v) {
  for (int c = 0; c < 3; ++c) {
    s += ' ';
    append_fmt(s, "%.6f", v[c]);
  }
}

double wrap_near(double a, double ref) {
  return a + 2 * M_PI * std::round((ref - a) / (2 * M_PI));
}

// Of the two Tait-Bryan solutions (a, b, c) and (a + pi, pi - b, c + pi), each shifted by
// multiples of 2 pi, the one nearest to the previous frame's angles.
Vec3 continuous_euler(const Vec3& e, const Vec3& prev) {
  Vec3 best{};
  double best_d = 1e300;
  for (int alt = 0; alt < 2; ++alt) {
    Vec3 c = alt == 0 ? e : Vec3{e[0] + M_PI, M_PI - e[1], e[2] + M_PI};
    double d = 0;
    for (int k = 0; k < 3; ++k) {
      c[k] = wrap_near(c[k], prev[k]);
      d += std::abs(c[k] - prev[k]);
    }
    if (d < best_d) best_d = d, best = c;
  }
  return best;
}

struct Writer {
  const std::array<Vec3, kNumJoints>& offsets;
  std::array<std::vector<int>, kNumBodyJoints> children;
  std::vector<int> order;  // BVH (depth-first) order of the 22 joints
  std::string out;

  void end_site(const Vec3& offset_m, int depth) {
    const std::string ind(static_cast<size_t>(depth), '\t');
    out += ind + "End Site\n" + ind + "{\n" + ind + "\tOFFSET";
    append_vec(out, kBvhUnitsPerMetre * bvh_from_zup(offset_m));
    out += "\n" + ind + "}\n";
  }

  void joint(int j, int depth) {
    const std::string ind(static_cast<size_t>(depth), '\t');
    order.push_back(j);
    out += ind + (j == 0 ? "ROOT " : "JOINT ") + std::string(motion::kSmplJointNames[j]) + "\n";
    out += ind + "{\n" + ind + "\tOFFSET";
    append_vec(out, kBvhUnitsPerMetre * bvh_from_zup(offsets[j]));
    out += "\n" + ind + "\tCHANNELS ";
    out += j == 0 ? "6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
                  : "3 Zrotation Xrotation Yrotation\n";
    for (int c : children[j]) {
      if (c < kNumBodyJoints) {
        joint(c, depth + 1);
      } else {
        end_site(offsets[c], depth + 1);  // the hands
      }
    }
    if (children[j].empty()) {
      const bool head = j == 15;
      end_site(head ? Vec3{0, 0, kHeadTop} : Vec3{0, -kToeLength, 0}, depth + 1);
    }
    out += ind + "}\n";
  }
};

}  // namespace

Vec3 bvh_from_zup(const Vec3& v) {
  return {v[0], v[2], -v[1]};
}
Vec3 zup_from_bvh(const Vec3& v) {
  return {v[0], -v[2], v[1]};
}

std::string write_bvh(const Motion& motion, BvhWriteReport* report, const Motion* bones_from) {
  const motion::FittedSkeleton fit = motion::fit_skeleton(motion, bones_from);
  const auto& offsets = fit.offsets;
  const auto& globals = fit.globals;

  Writer w{offsets, {}, {}, {}};
  for (int j = 1; j < kNumJoints; ++j) w.children[motion::kSmplParents[j]].push_back(j);
  w.out = "HIERARCHY\n";
  w.joint(0, 0);
  w.out += "MOTION\nFrames: " + std::to_string(motion.n_frames) + "\nFrame Time:";
  w.out += ' ';
  append_fmt(w.out, "%.8g", 1.0 / motion.fps);
  w.out += '\n';

  const Mat3& c = axes();
  const Mat3 ct = motion::transpose(c);
  const auto euler_of = [&](const motion::FrameRotations& g, int j, const Vec3& prev) {
    const int par = motion::kSmplParents[j];
    const Mat3 local = par < 0 ? g[j] : motion::transpose(g[par]) * g[j];
    return continuous_euler(motion::matrix_to_euler(kEulerOrder, c * local * ct), prev);
  };
  // An edit exported with its base (bones_from): frames that are the base's take the base's
  // own Euler chain, so their lines are the base's even where the edited frames before them
  // led the continuity to another, equivalent, solution.
  std::vector<std::array<Vec3, kNumBodyJoints>> base_euler;
  std::vector<char> is_base(static_cast<size_t>(motion.n_frames), 0);
  if (bones_from != nullptr) {
    const Motion& b = *bones_from;
    const auto base_globals = motion::fit_global_rotations(b, offsets);
    std::array<Vec3, kNumBodyJoints> p{};
    for (int t = 0; t < b.n_frames; ++t) {
      std::array<Vec3, kNumBodyJoints> e{};
      for (int j : w.order) e[j] = euler_of(base_globals[t], j, t == 0 ? Vec3{0, 0, 0} : p[j]);
      base_euler.push_back(e);
      p = e;
      if (t >= motion.n_frames) continue;
      const auto same = [t](const std::vector<double>& x, const std::vector<double>& y, size_t n) {
        return std::equal(x.begin() + t * n, x.begin() + (t + 1) * n, y.begin() + t * n);
      };
      is_base[t] = same(motion.poses, b.poses, kNumBodyJoints * 3) &&
                   same(motion.trans, b.trans, 3) && same(motion.joints, b.joints, kNumJoints * 3);
    }
  }
  std::array<Vec3, kNumBodyJoints> prev{};
  for (int t = 0; t < motion.n_frames; ++t) {
    const auto& g = globals[t];
    const Vec3 pelvis{motion.trans[3 * t], motion.trans[3 * t + 1], motion.trans[3 * t + 2]};
    const Vec3 root = kBvhUnitsPerMetre * bvh_from_zup(pelvis);
    std::string& s = w.out;
    for (int k = 0; k < 3; ++k) {
      if (k) s += ' ';
      append_fmt(s, "%.6f", root[k]);
    }
    for (int j : w.order) {
      const Vec3 e =
          is_base[t] ? base_euler[t][j] : euler_of(g, j, t == 0 ? Vec3{0, 0, 0} : prev[j]);
      prev[j] = e;
      for (int k = 0; k < 3; ++k) {
        s += ' ';
        append_fmt(s, "%.6f", e[k] * kRadToDeg);
      }
    }
    s += '\n';
  }

  if (report != nullptr) report->max_joint_error_m = fit.max_joint_error_m;
  return std::move(w.out);
}

}  // namespace stmc::io
