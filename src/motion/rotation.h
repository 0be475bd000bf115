// Rotation utilities in double precision, column-vector convention (v' = R v).
// Conventions match the reference (PyTorch3D): quaternions are (w, x, y, z); the 6D
// representation is the FIRST TWO ROWS of the matrix, row-major [R00 R01 R02 R10 R11 R12]
// (spec §6); Euler "ZYX" means R = Rz(a) * Ry(b) * Rx(c).
#pragma once

#include <array>
#include <cmath>

namespace stmc::motion {

using Vec3 = std::array<double, 3>;
using Quat = std::array<double, 4>;  // (w, x, y, z)

struct Mat3 {
  std::array<double, 9> m{1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major
  double& operator()(int r, int c) { return m[3 * r + c]; }
  double operator()(int r, int c) const { return m[3 * r + c]; }
  static Mat3 identity() { return Mat3{}; }
};

Mat3 operator*(const Mat3& a, const Mat3& b);
Vec3 operator*(const Mat3& a, const Vec3& v);
Vec3 operator+(const Vec3& a, const Vec3& b);
Vec3 operator-(const Vec3& a, const Vec3& b);
Vec3 operator*(double s, const Vec3& v);
Mat3 transpose(const Mat3& a);
double dot(const Vec3& a, const Vec3& b);
Vec3 cross(const Vec3& a, const Vec3& b);
double norm(const Vec3& a);
double det(const Mat3& a);

Mat3 rot_x(double angle);
Mat3 rot_y(double angle);
Mat3 rot_z(double angle);

// Rodrigues; exact identity for a zero vector, Taylor series near zero.
Mat3 axis_angle_to_matrix(const Vec3& aa);
// Angle in [0, pi]. Near pi the axis sign is not unique (compare rotations as matrices).
Vec3 matrix_to_axis_angle(const Mat3& r);

Mat3 quat_to_matrix(const Quat& q);  // q need not be unit: it is normalised first
Quat matrix_to_quat(const Mat3& r);  // w >= 0
Quat axis_angle_to_quat(const Vec3& aa);
Vec3 quat_to_axis_angle(const Quat& q);
// Shortest-path spherical interpolation, t in [0, 1].
Quat quat_slerp(const Quat& a, const Quat& b, double t);

// 6D: first two rows of R. Decoding is Gram-Schmidt on the two rows, b3 = b1 x b2, stacked as
// rows (PyTorch3D rotation_6d_to_matrix); works for non-orthonormal input.
std::array<double, 6> matrix_to_6d(const Mat3& r);
Mat3 rotation_6d_to_matrix(const double* d6);

// R = Rz(z) * Ry(y) * Rx(x); returns {z, y, x} (PyTorch3D matrix_to_euler_angles(., "ZYX")).
Vec3 matrix_to_euler_zyx(const Mat3& r);
// Generic intrinsic Euler angles for BVH: `order` is a permutation of "XYZ" as listed in the
// CHANNELS line; R = R_{order[0]}(a0) * R_{order[1]}(a1) * R_{order[2]}(a2) (angles in rad).
Mat3 euler_to_matrix(const char* order, const Vec3& angles);
Vec3 matrix_to_euler(const char* order, const Mat3& r);

}  // namespace stmc::motion
