// BVH export: our writer -> our reader -> generic BVH FK reproduces the motion's joints.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "io/bvh_reader.h"
#include "io/bvh_writer.h"
#include "io/safetensors.h"
#include "motion/kinematics.h"
#include "motion/pose_fit.h"
#include "motion/rest_pose.h"
#include "motion/skeleton.h"
#include "motion/synthetic_motion.h"
#include "test_support.h"

using namespace stmc;
using motion::Vec3;
using motion::operator*;

namespace {

// Joint positions [T, 24, 3] (Z-up, m) of a BVH written by write_bvh: the 22 joints by name,
// the hands from the wrists' End Sites.
std::vector<double> bvh_joints_zup(const io::Bvh& bvh) {
  const auto world = io::bvh_world_positions(bvh);
  std::array<int, kNumJoints> node{};
  for (int j = 0; j < kNumJoints; ++j) {
    const std::string name = j < kNumBodyJoints
                                 ? std::string(motion::kSmplJointNames[j])
                                 : std::string(motion::kSmplJointNames[j - 2]) + "_end";
    node[j] = bvh.find(name);
    EXPECT_GE(node[j], 0) << name;
  }
  const size_t n = bvh.nodes.size();
  std::vector<double> out(static_cast<size_t>(bvh.n_frames) * kNumJoints * 3);
  for (int t = 0; t < bvh.n_frames; ++t)
    for (int j = 0; j < kNumJoints; ++j) {
      const double* p = &world[(t * n + node[j]) * 3];
      const Vec3 z = (1.0 / io::kBvhUnitsPerMetre) * io::zup_from_bvh({p[0], p[1], p[2]});
      for (int c = 0; c < 3; ++c) out[(t * kNumJoints + j) * 3 + c] = z[c];
    }
  return out;
}

double max_joint_error(const std::vector<double>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double err = 0;
  for (size_t i = 0; i + 2 < a.size() && i + 2 < b.size(); i += 3)
    err = std::max(err, std::hypot(a[i] - b[i], a[i + 1] - b[i + 1], a[i + 2] - b[i + 2]));
  return err;
}

// Writes, re-reads and checks the round trip; returns the max joint error (m). `smooth`: the
// motion turns every joint by well under 90 degrees per frame, so its Euler angles must too.
double bvh_round_trip_error(const Motion& m, bool smooth = true) {
  io::BvhWriteReport report;
  const std::string text = io::write_bvh(m, &report);
  const io::Bvh bvh = io::parse_bvh(text);
  EXPECT_EQ(bvh.n_frames, m.n_frames);
  EXPECT_NEAR(bvh.frame_time, 1.0 / m.fps, 1e-9);
  EXPECT_EQ(bvh.n_channels, 6 + 21 * 3);
  EXPECT_EQ(bvh.nodes.size(), 22u + 5u);  // 22 joints + End Sites: 2 hands, 2 toes, head top
  double jump = 0;
  for (int t = 1; t < bvh.n_frames; ++t)
    for (int c = 3; c < bvh.n_channels; ++c)
      jump = std::max(jump, std::abs(bvh.value(t, c) - bvh.value(t - 1, c)));
  if (smooth) {
    EXPECT_LT(jump, 90.0);
  }
  const double err = max_joint_error(bvh_joints_zup(bvh), m.joints);
  // The writer's own estimate agrees with an independent read (up to the printed digits).
  EXPECT_NEAR(report.max_joint_error_m, err, 1e-5);
  return err;
}

Motion golden_motion(const io::SafeTensors& st, const std::string& prefix) {
  Motion m;
  m.poses = st.get(prefix + "poses").to_f64();
  m.trans = st.get(prefix + "trans").to_f64();
  m.joints = st.get(prefix + "joints").to_f64();
  m.n_frames = static_cast<int>(st.get(prefix + "trans").shape[0]);
  m.fps = 20.0;
  return m;
}

}  // namespace

TEST(BvhExport, SyntheticMotionsRoundTripWithin1cm) {
  for (const auto& name : motion::synthetic_motion_names()) {
    const Motion m = motion::make_synthetic_motion(name, 80);
    const double err = bvh_round_trip_error(m);
    std::printf("[ bvh     ] demo %s: max joint error %.3g m over %d frames\n", name.c_str(), err,
                m.n_frames);
    EXPECT_LT(err, 0.01) << name;
  }
}

// The golden decoded motions dec_pi.* (golden README §3) of every repr case: their source
// skeleton differs from our rest table, so only the fit makes the BVH match.
TEST(BvhExport, GoldenDecodedMotionsRoundTripWithin1cm) {
  const auto index = nlohmann::json::parse(core::read_file(test::golden_path("repr_cases.json")));
  int n = 0;
  double worst = 0;
  for (const auto& c : index["cases"]) {
    const auto st = io::SafeTensors::load(test::golden_path(c["file"].get<std::string>()));
    const double err = bvh_round_trip_error(golden_motion(st, "dec_pi."));
    EXPECT_LT(err, 0.01) << c["name"];
    worst = std::max(worst, err);
    ++n;
  }
  std::printf("[ golden  ] %d repr cases (dec_pi): max BVH joint error %.3g m\n", n, worst);
  EXPECT_GT(n, 0) << "repr_cases.json lists no cases (repr_c*.safetensors would hold them)";
}

// Inconsistent joints and rotations (decp_pi: decoded from perturbed features): the fit is
// bounded by the bone-length variation, and beats plain FK of the decoded rotations.
TEST(BvhExport, FitBeatsDecodedRotationsOnInconsistentMotions) {
  const auto index = nlohmann::json::parse(core::read_file(test::golden_path("repr_cases.json")));
  int n = 0;
  for (const auto& c : index["cases"]) {
    const auto st = io::SafeTensors::load(test::golden_path(c["file"].get<std::string>()));
    const Motion m = golden_motion(st, "decp_pi.");
    const double fitted = bvh_round_trip_error(m, /*smooth=*/false);  // noisy rotations
    const auto offsets = motion::rest_offsets(motion::median_bone_lengths(m.joints, m.n_frames));
    std::vector<motion::FrameRotations> decoded(static_cast<size_t>(m.n_frames));
    for (int t = 0; t < m.n_frames; ++t) {
      motion::FrameRotations local;
      for (int j = 0; j < kNumBodyJoints; ++j) {
        const double* a = &m.poses[(t * kNumBodyJoints + j) * 3];
        local[j] = motion::axis_angle_to_matrix({a[0], a[1], a[2]});
      }
      decoded[t] = motion::global_rotations(local);
    }
    const double plain =
        max_joint_error(motion::skeleton_positions(decoded, m.trans, offsets), m.joints);
    std::printf("[ golden  ] %s decp_pi: fitted %.3g m, decoded rotations %.3g m\n",
                c["name"].get<std::string>().c_str(), fitted, plain);
    EXPECT_LT(fitted, plain);
    ++n;
  }
  EXPECT_GT(n, 0) << "repr_cases.json lists no cases (repr_c*.safetensors would hold them)";
}

TEST(BvhExport, BestFitRotationRecoversAKnownRotation) {
  const motion::Mat3 r = motion::axis_angle_to_matrix({0.3, -1.2, 2.0});
  std::vector<Vec3> a = {{1, 0, 0}, {0, 2, 0.5}, {0.3, -0.2, 1}}, b;
  for (const auto& v : a) b.push_back(r * v);
  const motion::Mat3 q = motion::best_fit_rotation(a, b);
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(q.m[i], r.m[i], 1e-12);
  const motion::Mat3 s = motion::shortest_arc({1, 0, 0}, {0, 0, 3});
  const Vec3 v = s * Vec3{1, 0, 0};
  EXPECT_NEAR(v[2], 1.0, 1e-12);
  const Vec3 axis = s * Vec3{0, 1, 0};  // the arc's axis is unchanged
  EXPECT_NEAR(axis[1], 1.0, 1e-12);
}

TEST(BvhExport, AxesAreAProperRotationToYUpCentimetres) {
  const Vec3 up = io::bvh_from_zup({0, 0, 1}), fwd = io::bvh_from_zup({0, -1, 0}),
             left = io::bvh_from_zup({1, 0, 0});
  EXPECT_EQ(up, (Vec3{0, 1, 0}));   // Z-up -> Y-up
  EXPECT_EQ(fwd, (Vec3{0, 0, 1}));  // the rest pose faces +Z in BVH
  EXPECT_EQ(left, (Vec3{1, 0, 0}));
  // Handedness is kept: in both frames left x up = forward.
  EXPECT_EQ(motion::dot(motion::cross({1, 0, 0}, {0, 0, 1}), Vec3{0, -1, 0}), 1.0);
  EXPECT_EQ(motion::dot(motion::cross(left, up), fwd), 1.0);
  EXPECT_EQ(io::zup_from_bvh(io::bvh_from_zup({1, 2, 3})), (Vec3{1, 2, 3}));
}

TEST(BvhExport, RestTableMatchesTheGoldenSmplRestPose) {
  // Our hand-written T-pose directions agree with the SMPL rest joints of the golden files
  // within 6 degrees per bone (they are rounded and made symmetric; measured: 3.9 at most).
  const auto index = nlohmann::json::parse(core::read_file(test::golden_path("repr_cases.json")));
  const auto st =
      io::SafeTensors::load(test::golden_path(index["cases"][0]["file"].get<std::string>()));
  const auto rest = st.get("rest_joints").to_f64();
  const auto& dirs = motion::rest_bone_directions();
  for (int j = 1; j < kNumJoints; ++j) {
    const int p = motion::kSmplParents[j];
    const Vec3 d{rest[3 * j] - rest[3 * p], rest[3 * j + 1] - rest[3 * p + 1],
                 rest[3 * j + 2] - rest[3 * p + 2]};
    const double angle =
        std::acos(std::clamp(motion::dot(d, dirs[j]) / motion::norm(d), -1.0, 1.0));
    EXPECT_LT(angle, 6 * M_PI / 180) << motion::kSmplJointNames[j];
  }
}

// The writer keeps Euler angles continuous by switching to the equivalent solution
// (a + pi, pi - b, c + pi) when it is nearer the previous frame: that identity must hold for the
// order it writes (and does for every Tait-Bryan order).
TEST(BvhExport, EquivalentEulerSolutionIsTheSameRotation) {
  for (const char* order : {"ZXY", "XYZ", "XZY", "YXZ", "YZX", "ZYX"}) {
    const Vec3 e{0.4, -1.1, 2.5};
    const auto a = motion::euler_to_matrix(order, e);
    const auto b = motion::euler_to_matrix(order, {e[0] + M_PI, M_PI - e[1], e[2] + M_PI});
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(a.m[i], b.m[i], 1e-12) << order;
  }
}
