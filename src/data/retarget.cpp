#include "data/retarget.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "motion/kinematics.h"
#include "motion/rotation.h"
#include "motion/skeleton.h"
#include "stmc/error.h"

namespace stmc::data {
// Vec3 is a std::array, so its operators (motion/rotation.h) are not found by ADL.
using motion::operator+;
using motion::operator-;
using motion::operator*;

namespace {

using motion::Mat3;
using motion::Vec3;

Vec3 rest_at(const std::vector<double>& rest, int j) {
  return {rest[3 * j], rest[3 * j + 1], rest[3 * j + 2]};
}

Vec3 normalized(const Vec3& v) {
  const double n = motion::norm(v);
  return n > 0 ? (1.0 / n) * v : v;
}

// Rotation taking direction u to direction v with the smallest angle (no twist about v).
Mat3 minimal_rotation(const Vec3& u_in, const Vec3& v_in) {
  const Vec3 u = normalized(u_in), v = normalized(v_in);
  const Vec3 c = motion::cross(u, v);
  const double s = motion::norm(c), d = motion::dot(u, v);
  if (s < 1e-12) {
    if (d > 0) return Mat3::identity();
    // Antipodal: half a turn about any axis perpendicular to u.
    Vec3 axis = motion::cross(u, Vec3{1, 0, 0});
    if (motion::norm(axis) < 1e-6) axis = motion::cross(u, Vec3{0, 1, 0});
    return motion::axis_angle_to_matrix(M_PI * normalized(axis));
  }
  return motion::axis_angle_to_matrix(std::atan2(s, d) * ((1.0 / s) * c));
}

// Orthonormal frame (columns e1, e2, e3) from a primary direction a and a secondary b.
Mat3 frame_of(const Vec3& a, const Vec3& b) {
  const Vec3 e1 = normalized(a);
  const Vec3 e2 = normalized(b - motion::dot(b, e1) * e1);
  const Vec3 e3 = motion::cross(e1, e2);
  Mat3 m;
  for (int r = 0; r < 3; ++r) {
    m(r, 0) = e1[r];
    m(r, 1) = e2[r];
    m(r, 2) = e3[r];
  }
  return m;
}

// Rotation R with R * frame(rest) = frame(observed).
Mat3 align_frames(const Vec3& rest_a, const Vec3& rest_b, const Vec3& obs_a, const Vec3& obs_b) {
  return frame_of(obs_a, obs_b) * motion::transpose(frame_of(rest_a, rest_b));
}

// The first child of j among the 24 joints, or -1.
int child_of(int j) {
  for (int c = j + 1; c < kNumJoints; ++c)
    if (motion::kSmplParents[c] == j) return c;
  return -1;
}

// A resolved target: source joint indices and the fraction along their polyline.
struct Resolved {
  std::vector<int> idx;
  double t = 0;
};

Resolved resolve(const JointTarget& target, const std::map<std::string, int>& by_name,
                 const std::string& table) {
  Resolved r;
  r.t = target.t;
  for (const auto& n : target.chain) {
    auto it = by_name.find(n);
    if (it == by_name.end())
      throw_invalid("retarget (" + table + "): the source has no joint '" + n +
                    "' (is this the right skeleton table?)");
    r.idx.push_back(it->second);
  }
  return r;
}

// Point at arc-length fraction t along the polyline through `pts`.
Vec3 along(const std::vector<Vec3>& pts, double t) {
  if (pts.size() == 1) return pts[0];
  double total = 0;
  for (size_t i = 1; i < pts.size(); ++i) total += motion::norm(pts[i] - pts[i - 1]);
  if (total <= 0) return pts[0];
  double want = t * total;
  for (size_t i = 1; i < pts.size(); ++i) {
    const double seg = motion::norm(pts[i] - pts[i - 1]);
    if (want <= seg || i + 1 == pts.size()) {
      const double w = seg > 0 ? std::min(1.0, want / seg) : 0;
      return pts[i - 1] + w * (pts[i] - pts[i - 1]);
    }
    want -= seg;
  }
  return pts.back();
}

// A source joint's position in frame `t` (t = -1: the rest pose; frame 0 when there is none).
Vec3 raw_point(const SourceMotion& src, int t, int i) {
  const int n_src = static_cast<int>(src.joint_names.size());
  const double* p = t < 0 && src.rest_positions.size() == static_cast<size_t>(n_src) * 3
                        ? &src.rest_positions[static_cast<size_t>(i) * 3]
                        : &src.positions[(static_cast<size_t>(std::max(t, 0)) * n_src + i) * 3];
  return {p[0], p[1], p[2]};
}

// UpAxis::kAuto: the proper rotation taking the axis of +-X, +-Y, +-Z nearest to the rest
// pelvis -> neck direction onto +Z.
Mat3 auto_up_rotation(const SourceMotion& src, int pelvis, int neck) {
  const Vec3 up = raw_point(src, -1, neck) - raw_point(src, -1, pelvis);
  int axis = 0;
  for (int c = 1; c < 3; ++c)
    if (std::abs(up[c]) > std::abs(up[axis])) axis = c;
  Vec3 a{0, 0, 0};
  a[axis] = up[axis] < 0 ? -1.0 : 1.0;
  return minimal_rotation(a, Vec3{0, 0, 1});
}

// The rotation taking the source's axes to Z-up (retarget(), source_point).
Mat3 to_z_up(const SourceMotion& src, const RetargetTable& table, int pelvis, int neck) {
  if (table.up == UpAxis::kZ) return Mat3::identity();
  if (table.up == UpAxis::kAuto) return auto_up_rotation(src, pelvis, neck);
  // Y-up -> Z-up is a +90 degree turn about X: (x, y, z) -> (x, -z, y) (spec §12, issue #4).
  return motion::rot_x(M_PI / 2);
}

double leg_length(const std::array<Vec3, kNumJoints>& p) {
  return 0.5 * (motion::norm(p[4] - p[1]) + motion::norm(p[7] - p[4]) + motion::norm(p[5] - p[2]) +
                motion::norm(p[8] - p[5]));
}

}  // namespace

RestPoseCheck check_rest_pose(const SourceMotion& src, const RetargetTable& table) {
  std::map<std::string, int> by_name;
  for (int i = 0; i < static_cast<int>(src.joint_names.size()); ++i)
    by_name[src.joint_names[i]] = i;
  if (src.positions.size() < src.joint_names.size() * 3 &&
      src.rest_positions.size() != src.joint_names.size() * 3)
    throw_invalid("rest pose (" + table.name + "): the source has no positions");
  auto joint = [&](int smpl) {
    if (table.joints[smpl].empty())
      throw_internal("retarget table '" + table.name + "' has no target for " +
                     std::string(motion::kSmplJointNames[smpl]));
    return resolve(JointTarget{{table.joints[smpl].chain[0]}, 0}, by_name, table.name).idx[0];
  };
  const Mat3 r = to_z_up(src, table, joint(0), joint(12));
  auto below_horizontal = [&](int shoulder, int elbow) {
    const Vec3 d = r * (raw_point(src, -1, joint(elbow)) - raw_point(src, -1, joint(shoulder)));
    const double len = motion::norm(d);
    if (!(len > 0)) throw_invalid("rest pose (" + table.name + "): an upper arm has no length");
    return std::asin(std::clamp(-d[2] / len, -1.0, 1.0)) * 180.0 / M_PI;
  };
  RestPoseCheck c;
  c.left_deg = below_horizontal(16, 18);
  c.right_deg = below_horizontal(17, 19);
  c.arm_angle_deg = 0.5 * (c.left_deg + c.right_deg);
  const double a = c.arm_angle_deg;
  c.kind = a < -20 ? "arms up" : a < 20 ? "T-pose" : a <= 65 ? "A-pose" : "arms down";
  return c;
}

std::vector<double> motion_joints_from_poses(const std::vector<double>& poses,
                                             const std::vector<double>& pelvis, int n_frames,
                                             const std::vector<double>& rest_joints) {
  // forward_kinematics places the pelvis at trans + rest_0; Motion::trans is the pelvis itself.
  std::vector<double> transl(pelvis);
  for (int t = 0; t < n_frames; ++t)
    for (int c = 0; c < 3; ++c) transl[3 * t + c] -= rest_joints[c];
  return motion::forward_kinematics(poses, transl, rest_joints, n_frames);
}

Motion retarget(const SourceMotion& src, const RetargetTable& table, const RetargetOptions& opts,
                RetargetReport* report) {
  const int n_src = static_cast<int>(src.joint_names.size());
  if (src.n_frames < 2) throw_invalid("retarget: a clip needs at least 2 frames");
  if (!(src.fps > 0)) throw_invalid("retarget: the source frame rate must be positive");
  if (src.positions.size() != static_cast<size_t>(src.n_frames) * n_src * 3)
    throw_invalid("retarget: positions must be [T, J, 3] for the joint names given");
  if (opts.rest_joints.size() != kNumJoints * 3)
    throw_invalid("retarget: rest_joints must be [24, 3]");
  for (int j : {0, 1, 2, 4, 5, 7, 8, 12, 16, 17, 18, 19, 20, 21})
    if (table.joints[j].empty())
      throw_internal("retarget table '" + table.name + "' has no target for " +
                     std::string(motion::kSmplJointNames[j]));
  std::map<std::string, int> by_name;
  for (int i = 0; i < n_src; ++i) by_name[src.joint_names[i]] = i;

  const auto& rest = opts.rest_joints;
  std::array<Vec3, kNumJoints> r;
  for (int j = 0; j < kNumJoints; ++j) r[j] = rest_at(rest, j);

  std::array<Resolved, kNumJoints> targets;
  for (int j = 0; j < kNumJoints; ++j)
    if (!table.joints[j].empty()) targets[j] = resolve(table.joints[j], by_name, table.name);
  // SMPL spine1..3 sit on the source's pelvis-to-neck chain at our rest skeleton's fractions.
  {
    const double l1 = motion::norm(r[3] - r[0]), l2 = motion::norm(r[6] - r[3]);
    const double l3 = motion::norm(r[9] - r[6]), l4 = motion::norm(r[12] - r[9]);
    const double total = l1 + l2 + l3 + l4;
    const double frac[3] = {l1 / total, (l1 + l2) / total, (l1 + l2 + l3) / total};
    const int spine[3] = {3, 6, 9};
    for (int k = 0; k < 3; ++k)
      if (targets[spine[k]].idx.size() > 1) targets[spine[k]].t = frac[k];
  }
  Resolved head_top;
  if (!table.head_top.empty()) head_top = resolve(table.head_top, by_name, table.name);

  const int n = src.n_frames;
  const Mat3 up_rotation = table.up == UpAxis::kAuto
                               ? to_z_up(src, table, targets[0].idx[0], targets[12].idx[0])
                               : Mat3::identity();
  auto source_point = [&](int t, int i) {
    const double* p = &src.positions[(static_cast<size_t>(t) * n_src + i) * 3];
    // Y-up -> Z-up is a +90 degree turn about X: (x, y, z) -> (x, -z, y) (spec §12, issue #4).
    if (table.up == UpAxis::kY) return Vec3{p[0], -p[2], p[1]};
    if (table.up == UpAxis::kAuto) return up_rotation * Vec3{p[0], p[1], p[2]};
    return Vec3{p[0], p[1], p[2]};
  };
  auto target_point = [&](int t, const Resolved& res) {
    std::vector<Vec3> pts;
    for (int i : res.idx) pts.push_back(source_point(t, i));
    return along(pts, res.t);
  };

  // Mapped source points per frame, in source units (Z-up).
  std::vector<std::array<Vec3, kNumJoints>> p(n);
  std::vector<Vec3> top(n);
  std::vector<double> legs(n);
  for (int t = 0; t < n; ++t) {
    for (int j = 0; j < kNumJoints; ++j)
      if (!targets[j].idx.empty()) p[t][j] = target_point(t, targets[j]);
    if (!head_top.idx.empty()) top[t] = target_point(t, head_top);
    legs[t] = leg_length(p[t]);
  }
  std::nth_element(legs.begin(), legs.begin() + n / 2, legs.end());
  const double src_leg = legs[n / 2];
  if (!(src_leg > 0))
    throw_invalid("retarget (" + table.name + "): the source legs have no length");
  const double scale = leg_length(r) / src_leg;
  for (int t = 0; t < n; ++t) {
    for (auto& q : p[t]) q = scale * q;
    top[t] = scale * top[t];
  }

  Motion m;
  m.fps = src.fps;
  m.n_frames = n;
  m.poses.assign(static_cast<size_t>(n) * kNumBodyJoints * 3, 0.0);
  m.trans.assign(static_cast<size_t>(n) * 3, 0.0);
  const double tiny = 1e-6 * leg_length(r);
  for (int t = 0; t < n; ++t) {
    const auto& q = p[t];
    std::array<Mat3, kNumBodyJoints> g;
    g[0] = align_frames(r[1] - r[2], r[3] - r[0], q[1] - q[2], q[3] - q[0]);
    for (int j = 1; j < kNumBodyJoints; ++j) {
      const Mat3& gp = g[motion::kSmplParents[j]];
      if (j == 9) {  // spine3: left-right from the upper arms, up from the neck
        g[j] = align_frames(r[16] - r[17], r[12] - r[9], q[16] - q[17], q[12] - q[9]);
        continue;
      }
      Vec3 rest_dir, obs_dir;
      bool ok = false;
      if (j == 15) {
        if (!head_top.idx.empty()) {
          rest_dir = {0, 0, 1};  // the rest head looks ahead, its top straight up
          obs_dir = top[t] - q[15];
          ok = true;
        }
      } else {
        const int c = child_of(j);
        if (c >= 0 && !targets[c].idx.empty() && !targets[j].idx.empty()) {
          rest_dir = r[c] - r[j];
          obs_dir = q[c] - q[j];
          ok = true;
        }
      }
      if (ok && motion::norm(obs_dir) > tiny)
        g[j] = minimal_rotation(gp * rest_dir, obs_dir) * gp;
      else
        g[j] = gp;
    }
    for (int j = 0; j < kNumBodyJoints; ++j) {
      const Mat3 local = j == 0 ? g[0] : motion::transpose(g[motion::kSmplParents[j]]) * g[j];
      const Vec3 aa = motion::matrix_to_axis_angle(local);
      for (int c = 0; c < 3; ++c)
        m.poses[(static_cast<size_t>(t) * kNumBodyJoints + j) * 3 + c] = aa[c];
    }
    for (int c = 0; c < 3; ++c) m.trans[3 * t + c] = q[0][c];
  }
  m.joints = motion_joints_from_poses(m.poses, m.trans, n, rest);

  // On the ground (lowest joint of the clip at z = 0), first pelvis XY at the origin.
  double z_min = std::numeric_limits<double>::infinity();
  for (size_t i = 2; i < m.joints.size(); i += 3) z_min = std::min(z_min, m.joints[i]);
  const Vec3 shift{-m.trans[0], -m.trans[1], -z_min};
  for (int t = 0; t < n; ++t) {
    for (int c = 0; c < 3; ++c) m.trans[3 * t + c] += shift[c];
    for (int j = 0; j < kNumJoints; ++j)
      for (int c = 0; c < 3; ++c)
        m.joints[(static_cast<size_t>(t) * kNumJoints + j) * 3 + c] += shift[c];
  }

  if (report) {
    report->scale = scale;
    int upright = 0;
    std::array<double, kNumJoints> err{};
    for (int t = 0; t < n; ++t) {
      const double* jt = &m.joints[static_cast<size_t>(t) * kNumJoints * 3];
      if (jt[15 * 3 + 2] > jt[2]) ++upright;
      for (int j = 0; j < kNumJoints; ++j) {
        if (targets[j].idx.empty()) continue;
        const Vec3 q = p[t][j] + shift;
        err[j] += motion::norm(Vec3{jt[3 * j], jt[3 * j + 1], jt[3 * j + 2]} - q);
      }
    }
    for (int j = 0; j < kNumJoints; ++j)
      report->joint_error[j] =
          targets[j].idx.empty() ? std::numeric_limits<double>::quiet_NaN() : err[j] / n;
    for (int j = 0; j < kNumJoints; ++j) {
      const int par = j == 0 ? -1 : motion::kSmplParents[j];
      report->bone_angle_deg[j] = std::numeric_limits<double>::quiet_NaN();
      if (par < 0 || targets[j].idx.empty() || targets[par].idx.empty()) continue;
      double sum_angle = 0;
      for (int t = 0; t < n; ++t) {
        const double* jt = &m.joints[static_cast<size_t>(t) * kNumJoints * 3];
        const Vec3 a{jt[3 * j] - jt[3 * par], jt[3 * j + 1] - jt[3 * par + 1],
                     jt[3 * j + 2] - jt[3 * par + 2]};
        const Vec3 b = p[t][j] - p[t][par];
        const double c = motion::norm(motion::cross(a, b)), d = motion::dot(a, b);
        sum_angle += std::atan2(c, d) * 180.0 / M_PI;
      }
      report->bone_angle_deg[j] = sum_angle / n;
    }
    report->upright_fraction = static_cast<double>(upright) / n;
    // Foot skating: horizontal foot speed while the foot is near the ground.
    // Each measured against its own lowest foot height over the clip.
    auto skate = [&](auto&& foot_at) {
      double ground = std::numeric_limits<double>::infinity();
      for (int t = 0; t < n; ++t)
        for (int j : {10, 11}) ground = std::min(ground, foot_at(t, j)[2]);
      double sum_speed = 0;
      int count = 0;
      for (int t = 0; t + 1 < n; ++t)
        for (int j : {10, 11}) {
          const Vec3 a = foot_at(t, j), b = foot_at(t + 1, j);
          if (a[2] > ground + 0.05 || b[2] > ground + 0.05) continue;
          sum_speed += std::hypot(b[0] - a[0], b[1] - a[1]) * src.fps;
          ++count;
        }
      return count ? sum_speed / count : 0.0;
    };
    report->foot_skate = skate([&](int t, int j) {
      const double* q = &m.joints[(static_cast<size_t>(t) * kNumJoints + j) * 3];
      return Vec3{q[0], q[1], q[2]};
    });
    report->source_foot_skate = skate([&](int t, int j) { return p[t][j] + shift; });
  }
  if (std::abs(opts.out_fps - src.fps) < 1e-9) return m;
  Motion out = resample_motion(m, opts.out_fps, rest);
  // Ground again at the output rate: the lowest joint of the source-rate frames may fall
  // between two output frames (the encoder's ground is the output's lowest joint, spec §6).
  double out_min = std::numeric_limits<double>::infinity();
  for (size_t i = 2; i < out.joints.size(); i += 3) out_min = std::min(out_min, out.joints[i]);
  for (size_t i = 2; i < out.joints.size(); i += 3) out.joints[i] -= out_min;
  for (size_t i = 2; i < out.trans.size(); i += 3) out.trans[i] -= out_min;
  return out;
}

Motion resample_motion(const Motion& m, double out_fps, const std::vector<double>& rest_joints) {
  if (m.n_frames < 1 || !(m.fps > 0) || !(out_fps > 0))
    throw_invalid("resample_motion: needs frames and positive frame rates");
  const double duration = (m.n_frames - 1) / m.fps;
  // The tolerance absorbs frame times written with few digits (0.0333333 s).
  const int n_out = static_cast<int>(std::floor(duration * out_fps + 1e-3)) + 1;
  Motion out;
  out.fps = out_fps;
  out.n_frames = n_out;
  out.poses.resize(static_cast<size_t>(n_out) * kNumBodyJoints * 3);
  out.trans.resize(static_cast<size_t>(n_out) * 3);
  for (int k = 0; k < n_out; ++k) {
    const double f = k / out_fps * m.fps;
    int i = static_cast<int>(std::floor(f));
    i = std::clamp(i, 0, std::max(0, m.n_frames - 2));
    const int i1 = std::min(i + 1, m.n_frames - 1);
    const double w = std::clamp(f - i, 0.0, 1.0);
    for (int j = 0; j < kNumBodyJoints; ++j) {
      const double* a = &m.poses[(static_cast<size_t>(i) * kNumBodyJoints + j) * 3];
      const double* b = &m.poses[(static_cast<size_t>(i1) * kNumBodyJoints + j) * 3];
      const auto q = motion::quat_slerp(motion::axis_angle_to_quat({a[0], a[1], a[2]}),
                                        motion::axis_angle_to_quat({b[0], b[1], b[2]}), w);
      const Vec3 aa = motion::quat_to_axis_angle(q);
      for (int c = 0; c < 3; ++c)
        out.poses[(static_cast<size_t>(k) * kNumBodyJoints + j) * 3 + c] = aa[c];
    }
    for (int c = 0; c < 3; ++c)
      out.trans[3 * k + c] = (1 - w) * m.trans[3 * i + c] + w * m.trans[3 * i1 + c];
  }
  out.joints = motion_joints_from_poses(out.poses, out.trans, n_out, rest_joints);
  return out;
}

}  // namespace stmc::data
