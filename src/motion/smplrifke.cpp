#include "motion/smplrifke.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "motion/rotation.h"
#include "stmc/error.h"

namespace stmc::motion::smplrifke {

namespace {

constexpr int kJ = kNumBodyJoints;  // 22 rotations
constexpr int kP = kNumJoints;      // 24 positions

void check_finite(const double* v, size_t n, int per_frame, const char* what) {
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(v[i]))
      throw_invalid(std::string("smplrifke: ") + what + " has a non-finite value at frame " +
                    std::to_string(i / per_frame) + ", element " + std::to_string(i % per_frame));
}

void check_size(const char* what, size_t got, size_t per_frame, int n_frames) {
  const size_t expected = per_frame * static_cast<size_t>(std::max(n_frames, 0));
  if (got != expected)
    throw_invalid(std::string("smplrifke: ") + what + " has " + std::to_string(got) +
                  " values, expected " + std::to_string(expected) + " ([" +
                  std::to_string(n_frames) + ", " + std::to_string(per_frame) + "])");
}

// Angle of a rotation about Z (the reference takes matrix_to_axis_angle(.)[2]; atan2 is the
// same value in [-pi, pi] without the quaternion path's precision loss, golden README §3).
double z_angle(const Mat3& rz) {
  return std::atan2(rz(1, 0), rz(0, 0));
}

}  // namespace

std::vector<double> encode(const double* poses, const double* joints, int n_frames) {
  if (n_frames < kMinEncodeFrames)
    throw_invalid("smplrifke: encoding needs at least " + std::to_string(kMinEncodeFrames) +
                  " frames (velocities are frame differences), got " + std::to_string(n_frames));
  const int T = n_frames;
  check_finite(poses, static_cast<size_t>(T) * kJ * 3, kJ * 3, "poses [T, 22, 3]");
  check_finite(joints, static_cast<size_t>(T) * kP * 3, kP * 3, "joints [T, 24, 3]");

  // Ground: the lowest joint of the whole sequence.
  double ground = std::numeric_limits<double>::infinity();
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < kP; ++j) ground = std::min(ground, joints[(t * kP + j) * 3 + 2]);

  // Pelvis XY velocity [T, 2], last frame extrapolated with the last acceleration
  // (zero acceleration when T = 2).
  std::vector<double> vel(static_cast<size_t>(T) * 2);
  for (int t = 0; t + 1 < T; ++t)
    for (int k = 0; k < 2; ++k)
      vel[t * 2 + k] = joints[((t + 1) * kP) * 3 + k] - joints[(t * kP) * 3 + k];
  for (int k = 0; k < 2; ++k) {
    const double v1 = vel[(T - 2) * 2 + k];
    const double v2 = T >= 3 ? vel[(T - 3) * 2 + k] : v1;
    vel[(T - 1) * 2 + k] = v1 + (v1 - v2);
  }

  // Global orient = Rz(a) Ry(b) Rx(c) (PyTorch3D ZYX Euler); heading removed: Ry Rx.
  std::vector<Mat3> rot_z_t(T), orient_local(T);
  for (int t = 0; t < T; ++t) {
    const double* aa = poses + static_cast<size_t>(t) * kJ * 3;
    const Vec3 zyx = matrix_to_euler_zyx(axis_angle_to_matrix({aa[0], aa[1], aa[2]}));
    rot_z_t[t] = rot_z(zyx[0]);
    orient_local[t] = rot_y(zyx[1]) * rot_x(zyx[2]);
  }
  // Heading velocity: Rz[t+1] Rz[t]^T; last = vel[-1] (vel[-1] vel[-2]^T) (identity
  // acceleration when T = 2).
  std::vector<Mat3> vel_rot(T);
  for (int t = 0; t + 1 < T; ++t) vel_rot[t] = rot_z_t[t + 1] * transpose(rot_z_t[t]);
  {
    const Mat3& v1 = vel_rot[T - 2];
    const Mat3 acc = T >= 3 ? v1 * transpose(vel_rot[T - 3]) : Mat3::identity();
    vel_rot[T - 1] = v1 * acc;
  }

  std::vector<double> feats(static_cast<size_t>(T) * kNumFeats);
  for (int t = 0; t < T; ++t) {
    double* f = feats.data() + static_cast<size_t>(t) * kNumFeats;
    const double* p = joints + static_cast<size_t>(t) * kP * 3;
    const Mat3& rz = rot_z_t[t];
    const double pelvis_z = p[2] - ground;
    f[kRootHeight] = pelvis_z;
    // einsum("tkj,tk->tj", Rz[:2,:2], v) = Rz[:2,:2]^T v.
    const double vx = vel[t * 2], vy = vel[t * 2 + 1];
    f[kVelXY] = rz(0, 0) * vx + rz(1, 0) * vy;
    f[kVelXY + 1] = rz(0, 1) * vx + rz(1, 1) * vy;
    f[kVelHeading] = z_angle(vel_rot[t]);

    const auto d0 = matrix_to_6d(orient_local[t]);
    std::copy(d0.begin(), d0.end(), f + kRot6d);
    for (int j = 1; j < kJ; ++j) {
      const double* aa = poses + (static_cast<size_t>(t) * kJ + j) * 3;
      const auto d = matrix_to_6d(axis_angle_to_matrix({aa[0], aa[1], aa[2]}));
      std::copy(d.begin(), d.end(), f + kRot6d + 6 * j);
    }

    for (int j = 1; j < kP; ++j) {
      const double dx = p[j * 3] - p[0], dy = p[j * 3 + 1] - p[1];
      double* out = f + kLocalJoints + 3 * (j - 1);
      out[0] = rz(0, 0) * dx + rz(1, 0) * dy;
      out[1] = rz(0, 1) * dx + rz(1, 1) * dy;
      out[2] = (p[j * 3 + 2] - ground) - pelvis_z;
    }
  }
  return feats;
}

std::vector<double> encode(const std::vector<double>& poses, const std::vector<double>& joints,
                           int n_frames) {
  if (n_frames < kMinEncodeFrames)
    throw_invalid("smplrifke: encoding needs at least " + std::to_string(kMinEncodeFrames) +
                  " frames (velocities are frame differences), got " + std::to_string(n_frames));
  check_size("poses", poses.size(), kJ * 3, n_frames);
  check_size("joints", joints.size(), kP * 3, n_frames);
  return encode(poses.data(), joints.data(), n_frames);
}

std::vector<double> encode(const Motion& motion) {
  return encode(motion.poses, motion.joints, motion.n_frames);
}

SmplData decode(const double* feats, int n_frames, double first_angle) {
  if (n_frames < 1)
    throw_invalid("smplrifke: decoding needs at least 1 frame, got " + std::to_string(n_frames));
  if (!std::isfinite(first_angle)) throw_invalid("smplrifke: first_angle must be finite");
  const int T = n_frames;
  check_finite(feats, static_cast<size_t>(T) * kNumFeats, kNumFeats, "features [T, 205]");

  SmplData out;
  out.n_frames = T;
  out.poses.resize(static_cast<size_t>(T) * kJ * 3);
  out.trans.resize(static_cast<size_t>(T) * 3);
  out.joints.resize(static_cast<size_t>(T) * kP * 3);

  // Heading: theta_0 = first_angle, theta_t = first_angle + cumsum(dtheta[:-1]) (the last
  // velocity is the extrapolated dummy). Trajectory likewise from the world-frame velocity.
  double heading_sum = 0.0;
  double traj_x = 0.0, traj_y = 0.0;
  for (int t = 0; t < T; ++t) {
    const double* f = feats + static_cast<size_t>(t) * kNumFeats;
    if (t > 0) heading_sum += feats[static_cast<size_t>(t - 1) * kNumFeats + kVelHeading];
    const Mat3 rz = rot_z(first_angle + heading_sum);
    const double height = f[kRootHeight];

    double* joints = out.joints.data() + static_cast<size_t>(t) * kP * 3;
    joints[0] = traj_x;
    joints[1] = traj_y;
    joints[2] = height;
    for (int j = 1; j < kP; ++j) {
      const double* l = f + kLocalJoints + 3 * (j - 1);
      joints[j * 3] = rz(0, 0) * l[0] + rz(0, 1) * l[1] + traj_x;
      joints[j * 3 + 1] = rz(1, 0) * l[0] + rz(1, 1) * l[1] + traj_y;
      joints[j * 3 + 2] = l[2] + height;
    }
    out.trans[t * 3] = traj_x;
    out.trans[t * 3 + 1] = traj_y;
    out.trans[t * 3 + 2] = height;

    // Global orient: strip any Z rotation the features carry in joint 0, then re-apply the
    // integrated heading: R0 = Rz(theta) Ry Rx.
    double* poses = out.poses.data() + static_cast<size_t>(t) * kJ * 3;
    const Vec3 zyx = matrix_to_euler_zyx(rotation_6d_to_matrix(f + kRot6d));
    const Vec3 aa0 = matrix_to_axis_angle(rz * rot_y(zyx[1]) * rot_x(zyx[2]));
    std::copy(aa0.begin(), aa0.end(), poses);
    for (int j = 1; j < kJ; ++j) {
      const Vec3 aa = matrix_to_axis_angle(rotation_6d_to_matrix(f + kRot6d + 6 * j));
      std::copy(aa.begin(), aa.end(), poses + 3 * j);
    }

    // Advance the trajectory with this frame's velocity (einsum "bjk,bk->bj": Rz[:2,:2] v).
    const double vx = f[kVelXY], vy = f[kVelXY + 1];
    traj_x += rz(0, 0) * vx + rz(0, 1) * vy;
    traj_y += rz(1, 0) * vx + rz(1, 1) * vy;
  }
  return out;
}

SmplData decode(const float* feats, int n_frames, double first_angle) {
  if (n_frames < 1)
    throw_invalid("smplrifke: decoding needs at least 1 frame, got " + std::to_string(n_frames));
  const std::vector<double> wide(feats, feats + static_cast<size_t>(n_frames) * kNumFeats);
  return decode(wide.data(), n_frames, first_angle);
}

namespace {
int frames_of(size_t size) {
  if (size == 0 || size % kNumFeats != 0)
    throw_invalid("smplrifke: the feature array has " + std::to_string(size) +
                  " values, expected a positive multiple of 205 ([T, 205])");
  return static_cast<int>(size / kNumFeats);
}
}  // namespace

SmplData decode(const std::vector<double>& feats, double first_angle) {
  return decode(feats.data(), frames_of(feats.size()), first_angle);
}

SmplData decode(const std::vector<float>& feats, double first_angle) {
  return decode(feats.data(), frames_of(feats.size()), first_angle);
}

Motion to_motion(SmplData data, double fps) {
  Motion m;
  m.fps = fps;
  m.n_frames = data.n_frames;
  m.poses = std::move(data.poses);
  m.trans = std::move(data.trans);
  m.joints = std::move(data.joints);
  return m;
}

Motion decode_motion(const double* feats, int n_frames, double first_angle, double fps) {
  return to_motion(decode(feats, n_frames, first_angle), fps);
}

Motion decode_motion(const float* feats, int n_frames, double first_angle, double fps) {
  return to_motion(decode(feats, n_frames, first_angle), fps);
}

}  // namespace stmc::motion::smplrifke
