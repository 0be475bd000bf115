#include "motion/rotation.h"

#include <algorithm>
#include <cstring>

#include "stmc/error.h"

namespace stmc::motion {

Mat3 operator*(const Mat3& a, const Mat3& b) {
  Mat3 c;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) c(i, j) = a(i, 0) * b(0, j) + a(i, 1) * b(1, j) + a(i, 2) * b(2, j);
  return c;
}
Vec3 operator*(const Mat3& a, const Vec3& v) {
  return {a(0, 0) * v[0] + a(0, 1) * v[1] + a(0, 2) * v[2],
          a(1, 0) * v[0] + a(1, 1) * v[1] + a(1, 2) * v[2],
          a(2, 0) * v[0] + a(2, 1) * v[1] + a(2, 2) * v[2]};
}
Vec3 operator+(const Vec3& a, const Vec3& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
Vec3 operator-(const Vec3& a, const Vec3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
Vec3 operator*(double s, const Vec3& v) {
  return {s * v[0], s * v[1], s * v[2]};
}
Mat3 transpose(const Mat3& a) {
  Mat3 t;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) t(i, j) = a(j, i);
  return t;
}
double dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double norm(const Vec3& a) {
  return std::sqrt(dot(a, a));
}
double det(const Mat3& a) {
  return a(0, 0) * (a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1)) -
         a(0, 1) * (a(1, 0) * a(2, 2) - a(1, 2) * a(2, 0)) +
         a(0, 2) * (a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0));
}

Mat3 rot_x(double t) {
  const double c = std::cos(t), s = std::sin(t);
  Mat3 r;
  r.m = {1, 0, 0, 0, c, -s, 0, s, c};
  return r;
}
Mat3 rot_y(double t) {
  const double c = std::cos(t), s = std::sin(t);
  Mat3 r;
  r.m = {c, 0, s, 0, 1, 0, -s, 0, c};
  return r;
}
Mat3 rot_z(double t) {
  const double c = std::cos(t), s = std::sin(t);
  Mat3 r;
  r.m = {c, -s, 0, s, c, 0, 0, 0, 1};
  return r;
}

Mat3 axis_angle_to_matrix(const Vec3& aa) {
  const double th2 = dot(aa, aa);
  const double th = std::sqrt(th2);
  // R = I + a K + b K^2 with a = sin(th)/th, b = (1-cos(th))/th^2.
  double a, b;
  if (th < 1e-6) {
    a = 1.0 - th2 / 6.0;
    b = 0.5 - th2 / 24.0;
  } else {
    a = std::sin(th) / th;
    b = (1.0 - std::cos(th)) / th2;
  }
  const double x = aa[0], y = aa[1], z = aa[2];
  Mat3 r;
  r.m = {1 - b * (y * y + z * z), -a * z + b * x * y,      a * y + b * x * z,
         a * z + b * x * y,       1 - b * (x * x + z * z), -a * x + b * y * z,
         -a * y + b * x * z,      a * x + b * y * z,       1 - b * (x * x + y * y)};
  return r;
}

Quat matrix_to_quat(const Mat3& r) {
  // Shepperd's method: pick the largest of the four candidates for numerical stability.
  const double tr = r(0, 0) + r(1, 1) + r(2, 2);
  Quat q;
  if (tr > r(0, 0) && tr > r(1, 1) && tr > r(2, 2)) {
    const double s = 2.0 * std::sqrt(std::max(0.0, 1.0 + tr));
    q = {0.25 * s, (r(2, 1) - r(1, 2)) / s, (r(0, 2) - r(2, 0)) / s, (r(1, 0) - r(0, 1)) / s};
  } else if (r(0, 0) > r(1, 1) && r(0, 0) > r(2, 2)) {
    const double s = 2.0 * std::sqrt(std::max(0.0, 1.0 + r(0, 0) - r(1, 1) - r(2, 2)));
    q = {(r(2, 1) - r(1, 2)) / s, 0.25 * s, (r(0, 1) + r(1, 0)) / s, (r(0, 2) + r(2, 0)) / s};
  } else if (r(1, 1) > r(2, 2)) {
    const double s = 2.0 * std::sqrt(std::max(0.0, 1.0 + r(1, 1) - r(0, 0) - r(2, 2)));
    q = {(r(0, 2) - r(2, 0)) / s, (r(0, 1) + r(1, 0)) / s, 0.25 * s, (r(1, 2) + r(2, 1)) / s};
  } else {
    const double s = 2.0 * std::sqrt(std::max(0.0, 1.0 + r(2, 2) - r(0, 0) - r(1, 1)));
    q = {(r(1, 0) - r(0, 1)) / s, (r(0, 2) + r(2, 0)) / s, (r(1, 2) + r(2, 1)) / s, 0.25 * s};
  }
  if (q[0] < 0) q = {-q[0], -q[1], -q[2], -q[3]};
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  return {q[0] / n, q[1] / n, q[2] / n, q[3] / n};
}

Mat3 quat_to_matrix(const Quat& qin) {
  const double n = std::sqrt(qin[0] * qin[0] + qin[1] * qin[1] + qin[2] * qin[2] + qin[3] * qin[3]);
  if (n == 0) return Mat3::identity();
  const double w = qin[0] / n, x = qin[1] / n, y = qin[2] / n, z = qin[3] / n;
  Mat3 r;
  r.m = {1 - 2 * (y * y + z * z), 2 * (x * y - z * w),     2 * (x * z + y * w),
         2 * (x * y + z * w),     1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
         2 * (x * z - y * w),     2 * (y * z + x * w),     1 - 2 * (x * x + y * y)};
  return r;
}

Quat axis_angle_to_quat(const Vec3& aa) {
  const double th = norm(aa);
  if (th < 1e-12) return {1.0, 0.5 * aa[0], 0.5 * aa[1], 0.5 * aa[2]};
  const double s = std::sin(0.5 * th) / th;
  return {std::cos(0.5 * th), s * aa[0], s * aa[1], s * aa[2]};
}

Vec3 quat_to_axis_angle(const Quat& qin) {
  Quat q = qin;
  if (q[0] < 0) q = {-q[0], -q[1], -q[2], -q[3]};
  const double sn = std::sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  const double angle = 2.0 * std::atan2(sn, q[0]);  // in [0, pi]
  // angle / sin(angle/2), with its limit 2 at zero.
  const double k = sn < 1e-12 ? 2.0 / std::max(q[0], 1e-300) : angle / sn;
  return {k * q[1], k * q[2], k * q[3]};
}

Vec3 matrix_to_axis_angle(const Mat3& r) {
  return quat_to_axis_angle(matrix_to_quat(r));
}

Quat quat_slerp(const Quat& a, const Quat& bin, double t) {
  Quat b = bin;
  double c = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
  if (c < 0) {
    c = -c;
    b = {-b[0], -b[1], -b[2], -b[3]};
  }
  double wa, wb;
  if (c > 0.9995) {  // nearly parallel: lerp, then normalise
    wa = 1 - t;
    wb = t;
  } else {
    const double th = std::acos(std::min(1.0, c));
    const double s = std::sin(th);
    wa = std::sin((1 - t) * th) / s;
    wb = std::sin(t * th) / s;
  }
  Quat q = {wa * a[0] + wb * b[0], wa * a[1] + wb * b[1], wa * a[2] + wb * b[2],
            wa * a[3] + wb * b[3]};
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  return {q[0] / n, q[1] / n, q[2] / n, q[3] / n};
}

std::array<double, 6> matrix_to_6d(const Mat3& r) {
  return {r(0, 0), r(0, 1), r(0, 2), r(1, 0), r(1, 1), r(1, 2)};
}

Mat3 rotation_6d_to_matrix(const double* d6) {
  Vec3 a1{d6[0], d6[1], d6[2]}, a2{d6[3], d6[4], d6[5]};
  // PyTorch3D: F.normalize uses max(norm, eps=1e-12).
  const double n1 = std::max(norm(a1), 1e-12);
  Vec3 b1 = (1.0 / n1) * a1;
  Vec3 b2 = a2 - dot(b1, a2) * b1;
  const double n2 = std::max(norm(b2), 1e-12);
  b2 = (1.0 / n2) * b2;
  const Vec3 b3 = cross(b1, b2);
  Mat3 r;
  r.m = {b1[0], b1[1], b1[2], b2[0], b2[1], b2[2], b3[0], b3[1], b3[2]};
  return r;
}

Vec3 matrix_to_euler_zyx(const Mat3& r) {
  // R = Rz(a) Ry(b) Rx(c): R20 = -sin(b), R21 = cos(b) sin(c), R22 = cos(b) cos(c),
  // R10 = sin(a) cos(b), R00 = cos(a) cos(b).
  const double b = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  const double a = std::atan2(r(1, 0), r(0, 0));
  const double c = std::atan2(r(2, 1), r(2, 2));
  return {a, b, c};
}

namespace {
int axis_index(char c) {
  switch (c) {
    case 'X':
    case 'x':
      return 0;
    case 'Y':
    case 'y':
      return 1;
    case 'Z':
    case 'z':
      return 2;
  }
  throw_internal(std::string("bad Euler axis '") + c + "'");
}
Mat3 rot_axis(int axis, double t) {
  return axis == 0 ? rot_x(t) : axis == 1 ? rot_y(t) : rot_z(t);
}
}  // namespace

Mat3 euler_to_matrix(const char* order, const Vec3& angles) {
  if (std::strlen(order) != 3) throw_internal("Euler order must have 3 axes");
  return rot_axis(axis_index(order[0]), angles[0]) * rot_axis(axis_index(order[1]), angles[1]) *
         rot_axis(axis_index(order[2]), angles[2]);
}

Vec3 matrix_to_euler(const char* order, const Mat3& r) {
  // Intrinsic Tait-Bryan angles for R = R_i(a) R_j(b) R_k(c) with (i, j, k) a permutation.
  if (std::strlen(order) != 3) throw_internal("Euler order must have 3 axes");
  const int i = axis_index(order[0]), j = axis_index(order[1]), k = axis_index(order[2]);
  if (i == j || j == k || i == k) throw_internal("Euler order must use three different axes");
  // Parity: +1 for cyclic (XYZ, YZX, ZXY), -1 otherwise.
  const double sgn = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
  // For R = R_i(a) R_j(b) R_k(c): R[i][k] = sgn * sin(b).
  const double b = std::asin(std::clamp(sgn * r(i, k), -1.0, 1.0));
  double a, c;
  if (std::abs(r(i, k)) < 1.0 - 1e-12) {
    a = std::atan2(-sgn * r(j, k), r(k, k));
    c = std::atan2(-sgn * r(i, j), r(i, i));
  } else {  // gimbal lock: put everything into a
    c = 0.0;
    a = std::atan2(sgn * r(k, j), r(j, j));
  }
  return {a, b, c};
}

}  // namespace stmc::motion
