#include "motion/pose_fit.h"

#include <algorithm>
#include <cmath>

#include "motion/kinematics.h"
#include "motion/rest_pose.h"
#include "motion/skeleton.h"
#include "stmc/error.h"

namespace stmc::motion {

namespace {

// Eigenvector of the largest eigenvalue of a symmetric 4x4 matrix (cyclic Jacobi).
std::array<double, 4> top_eigenvector(std::array<std::array<double, 4>, 4> a) {
  std::array<std::array<double, 4>, 4> v{};
  for (int i = 0; i < 4; ++i) v[i][i] = 1.0;
  for (int sweep = 0; sweep < 50; ++sweep) {
    double off = 0;
    for (int p = 0; p < 4; ++p)
      for (int q = p + 1; q < 4; ++q) off += a[p][q] * a[p][q];
    if (off < 1e-30) break;
    for (int p = 0; p < 4; ++p)
      for (int q = p + 1; q < 4; ++q) {
        if (std::abs(a[p][q]) < 1e-300) continue;
        const double theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
        const double t =
            (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1.0 / std::sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < 4; ++k) {  // A <- A J (columns p, q)
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < 4; ++k) {  // A <- J^T A (rows p, q)
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        for (int k = 0; k < 4; ++k) {
          const double vkp = v[k][p], vkq = v[k][q];
          v[k][p] = c * vkp - s * vkq;
          v[k][q] = s * vkp + c * vkq;
        }
      }
  }
  int best = 0;
  for (int i = 1; i < 4; ++i)
    if (a[i][i] > a[best][best]) best = i;
  return {v[0][best], v[1][best], v[2][best], v[3][best]};
}

}  // namespace

Mat3 best_fit_rotation(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  if (a.size() != b.size()) throw_internal("best_fit_rotation: a and b differ in size");
  double s[3][3] = {};  // S = sum a b^T
  for (size_t i = 0; i < a.size(); ++i)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) s[r][c] += a[i][r] * b[i][c];
  double scale = 0;
  for (auto& row : s)
    for (double x : row) scale = std::max(scale, std::abs(x));
  if (scale < 1e-18) return Mat3::identity();
  const double sxx = s[0][0], sxy = s[0][1], sxz = s[0][2], syx = s[1][0], syy = s[1][1],
               syz = s[1][2], szx = s[2][0], szy = s[2][1], szz = s[2][2];
  std::array<std::array<double, 4>, 4> n = {{
      {sxx + syy + szz, syz - szy, szx - sxz, sxy - syx},
      {syz - szy, sxx - syy - szz, sxy + syx, szx + sxz},
      {szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy},
      {sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz},
  }};
  const auto q = top_eigenvector(n);
  return quat_to_matrix({q[0], q[1], q[2], q[3]});
}

Mat3 shortest_arc(const Vec3& a, const Vec3& b) {
  const double na = norm(a), nb = norm(b);
  if (na < 1e-12 || nb < 1e-12) return Mat3::identity();
  const Vec3 u = (1.0 / na) * a, v = (1.0 / nb) * b;
  const double c = dot(u, v);
  if (c < -1.0 + 1e-12) {  // opposite: half turn about any axis orthogonal to u
    Vec3 axis = cross(u, Vec3{1, 0, 0});
    if (norm(axis) < 1e-6) axis = cross(u, Vec3{0, 1, 0});
    return axis_angle_to_matrix((M_PI / norm(axis)) * axis);
  }
  // q = (1 + c, u x v) normalised is the half-angle quaternion of the arc.
  const Vec3 w = cross(u, v);
  return quat_to_matrix({1.0 + c, w[0], w[1], w[2]});
}

std::vector<FrameRotations> fit_global_rotations(const Motion& motion,
                                                 const std::array<Vec3, kNumJoints>& offsets) {
  motion.validate();
  std::array<std::vector<int>, kNumBodyJoints> children;
  for (int j = 1; j < kNumJoints; ++j) children[kSmplParents[j]].push_back(j);

  std::vector<FrameRotations> out(static_cast<size_t>(motion.n_frames));
  std::vector<Vec3> a, b;
  for (int t = 0; t < motion.n_frames; ++t) {
    FrameRotations local;
    for (int j = 0; j < kNumBodyJoints; ++j) {
      const double* p = &motion.poses[(static_cast<size_t>(t) * kNumBodyJoints + j) * 3];
      local[j] = axis_angle_to_matrix({p[0], p[1], p[2]});
    }
    FrameRotations g = global_rotations(local);
    const double* jt = &motion.joints[static_cast<size_t>(t) * kNumJoints * 3];
    auto joint = [jt](int k) { return Vec3{jt[3 * k], jt[3 * k + 1], jt[3 * k + 2]}; };
    // Joints in index order visit parents first; p holds the fitted skeleton's positions, and
    // each bone is aimed from its fitted start at the observed end, so errors do not add up.
    std::array<Vec3, kNumJoints> p;
    p[0] = {motion.trans[3 * t], motion.trans[3 * t + 1], motion.trans[3 * t + 2]};
    for (int j = 0; j < kNumBodyJoints; ++j) {
      const auto& ch = children[j];
      if (ch.size() == 1) {
        g[j] = shortest_arc(g[j] * offsets[ch[0]], joint(ch[0]) - p[j]) * g[j];
      } else if (ch.size() > 1) {
        a.clear();
        b.clear();
        for (int c : ch) {
          a.push_back(g[j] * offsets[c]);
          b.push_back(joint(c) - p[j]);
        }
        g[j] = best_fit_rotation(a, b) * g[j];
      }
      for (int c : ch) p[c] = p[j] + g[j] * offsets[c];
    }
    out[t] = g;
  }
  return out;
}

std::vector<double> skeleton_positions(const std::vector<FrameRotations>& globals,
                                       const std::vector<double>& pelvis,
                                       const std::array<Vec3, kNumJoints>& offsets) {
  const size_t n = globals.size();
  if (pelvis.size() != n * 3) throw_internal("skeleton_positions: pelvis must be [T, 3]");
  std::vector<double> out(n * kNumJoints * 3);
  for (size_t t = 0; t < n; ++t) {
    double* p = &out[t * kNumJoints * 3];
    for (int c = 0; c < 3; ++c) p[c] = pelvis[3 * t + c];
    for (int j = 1; j < kNumJoints; ++j) {
      const int par = kSmplParents[j];
      const Vec3 d = globals[t][par] * offsets[j];
      for (int c = 0; c < 3; ++c) p[3 * j + c] = p[3 * par + c] + d[c];
    }
  }
  return out;
}

FittedSkeleton fit_skeleton(const Motion& motion, const Motion* bones_from) {
  motion.validate();
  const Motion& bones = bones_from != nullptr ? *bones_from : motion;
  if (bones_from != nullptr) bones_from->validate();
  FittedSkeleton s;
  s.offsets = rest_offsets(median_bone_lengths(bones.joints, bones.n_frames));
  s.globals = fit_global_rotations(motion, s.offsets);
  const auto fk = skeleton_positions(s.globals, motion.trans, s.offsets);
  for (size_t i = 0; i + 2 < fk.size(); i += 3) {
    const double dx = fk[i] - motion.joints[i], dy = fk[i + 1] - motion.joints[i + 1],
                 dz = fk[i + 2] - motion.joints[i + 2];
    s.max_joint_error_m = std::max(s.max_joint_error_m, std::sqrt(dx * dx + dy * dy + dz * dz));
  }
  return s;
}

}  // namespace stmc::motion
