#include "io/body_mesh.h"

#include <cmath>

#include "motion/skeleton.h"
#include "stmc/error.h"

namespace stmc::io {

using motion::Vec3;
using motion::operator*;
using motion::operator+;
using motion::operator-;

namespace {

constexpr int kRings = 8;      // latitude steps pole to pole
constexpr int kSegments = 12;  // longitude steps

// Bone radius (m) of the bone parent(j) -> j, by j; a human-ish silhouette, not a body model.
constexpr std::array<double, kNumJoints> kRadius = {
    0,     0.075, 0.075, 0.085, 0.055, 0.055, 0.09, 0.04, 0.04,  0.10,  0.04, 0.04,
    0.045, 0.045, 0.045, 0.05,  0.05,  0.05,  0.04, 0.04, 0.035, 0.035, 0.03, 0.03};

Vec3 unit(const Vec3& v) {
  const double n = motion::norm(v);
  return n > 0 ? (1.0 / n) * v : Vec3{0, 0, 1};
}

// An ellipsoid with its long axis from a to b (semi-axis |b - a| / 2 + r / 2, so neighbouring
// pieces overlap at the joints) and radius r across, rigidly bound to `joint`.
void add_ellipsoid(BodyMesh& m, const Vec3& a, const Vec3& b, double r, int joint) {
  const Vec3 u = unit(b - a);
  const Vec3 helper = std::abs(u[2]) < 0.9 ? Vec3{0, 0, 1} : Vec3{1, 0, 0};
  const Vec3 v = unit(motion::cross(u, helper));
  const Vec3 w = motion::cross(u, v);
  const Vec3 c = 0.5 * (a + b);
  const double h = 0.5 * motion::norm(b - a) + 0.5 * r;
  if (m.positions.size() + (kRings + 1) * kSegments > 65535)
    throw_internal("build_body_mesh: too many vertices for 16-bit indices");
  const auto base = static_cast<uint16_t>(m.positions.size());
  for (int i = 0; i <= kRings; ++i) {
    const double lat = M_PI * i / kRings;  // 0 at a's end .. pi at b's end
    for (int k = 0; k < kSegments; ++k) {
      const double lon = 2 * M_PI * k / kSegments;
      const double su = -std::cos(lat), sv = std::sin(lat) * std::cos(lon),
                   sw = std::sin(lat) * std::sin(lon);
      m.positions.push_back(c + (h * su) * u + (r * sv) * v + (r * sw) * w);
      // The gradient of the ellipsoid's implicit equation is its outward normal.
      m.normals.push_back(unit((su / h) * u + (sv / r) * v + (sw / r) * w));
      m.joints.push_back(static_cast<uint8_t>(joint));
    }
  }
  for (int i = 0; i < kRings; ++i)
    for (int k = 0; k < kSegments; ++k) {
      const int k1 = (k + 1) % kSegments;
      const auto p00 = static_cast<uint16_t>(base + i * kSegments + k);
      const auto p01 = static_cast<uint16_t>(base + i * kSegments + k1);
      const auto p10 = static_cast<uint16_t>(base + (i + 1) * kSegments + k);
      const auto p11 = static_cast<uint16_t>(base + (i + 1) * kSegments + k1);
      // (u, v, w) is right-handed and latitude runs from -u to +u: this order faces outwards.
      // The rings at the poles collapse to a point, so skip their zero-area triangles.
      if (i != kRings - 1) m.indices.insert(m.indices.end(), {p00, p11, p10});
      if (i != 0) m.indices.insert(m.indices.end(), {p00, p01, p11});
    }
}

}  // namespace

BodyMesh build_body_mesh(const std::array<Vec3, kNumJoints>& rest_world) {
  BodyMesh m;
  for (int j = 1; j < kNumJoints; ++j) {
    const int par = motion::kSmplParents[j];
    add_ellipsoid(m, rest_world[par], rest_world[j], kRadius[j], par);
  }
  // Leaves: the head upwards (+Z) from the head joint, the toes forwards (-Y) from the feet.
  constexpr int kHead = 15, kLeftFoot = 10, kRightFoot = 11;
  add_ellipsoid(m, rest_world[kHead], rest_world[kHead] + Vec3{0, 0, 0.2}, 0.09, kHead);
  for (int f : {kLeftFoot, kRightFoot})
    add_ellipsoid(m, rest_world[f], rest_world[f] + Vec3{0, -0.06, 0}, 0.035, f);
  return m;
}

}  // namespace stmc::io
