#include "data/retarget.h"

#include <gtest/gtest.h>

#include <cmath>

#include "io/safetensors.h"
#include "motion/kinematics.h"
#include "motion/rotation.h"
#include "motion/skeleton.h"
#include "stmc/error.h"
#include "test_support.h"

using namespace stmc;
using motion::operator+;
using motion::operator-;
using motion::operator*;

namespace {

std::vector<double> golden_rest() {
  return io::SafeTensors::load(test::golden_path("repr_c0.safetensors"))
      .get("rest_joints")
      .to_f64();
}

// A table that maps SMPL onto itself (joint names = SMPL names, a straight spine chain).
data::RetargetTable smpl_table() {
  data::RetargetTable t;
  t.name = "smpl-self";
  t.up = data::UpAxis::kY;
  for (int j = 0; j < kNumJoints; ++j) t.joints[j] = {{std::string(motion::kSmplJointNames[j])}, 0};
  const std::vector<std::string> spine = {"pelvis", "spine1", "spine2", "spine3", "neck"};
  for (int j : {3, 6, 9}) t.joints[j] = {spine, 0};
  return t;
}

// joints [T, 24, 3] (Z-up, m) -> a Y-up centimetre source with SMPL joint names.
data::SourceMotion as_source(const std::vector<double>& joints, int n, double fps) {
  data::SourceMotion s;
  for (auto name : motion::kSmplJointNames) s.joint_names.emplace_back(name);
  s.n_frames = n;
  s.fps = fps;
  s.positions.resize(joints.size());
  for (size_t i = 0; i < joints.size(); i += 3) {  // Z-up (x, y, z) -> Y-up (x, z, -y)
    s.positions[i] = 100 * joints[i];
    s.positions[i + 1] = 100 * joints[i + 2];
    s.positions[i + 2] = -100 * joints[i + 1];
  }
  return s;
}

// Synthetic poses [T, 22, 3]: smooth waves on every joint except the collars (whose rotation
// the spine3 frame cannot see, retarget.h), a turning, moving pelvis.
void synth(int n, std::vector<double>* poses, std::vector<double>* transl) {
  poses->assign(static_cast<size_t>(n) * 66, 0.0);
  transl->assign(static_cast<size_t>(n) * 3, 0.0);
  for (int t = 0; t < n; ++t) {
    for (int j = 0; j < 22; ++j) {
      if (j == 13 || j == 14) continue;
      for (int c = 0; c < 3; ++c)
        (*poses)[(t * 22 + j) * 3 + c] = 0.3 * std::sin(0.05 * t * (j + 1) + c + j);
    }
    (*poses)[t * 66 + 2] = 0.02 * t;  // heading about Z
    (*transl)[t * 3 + 0] = 0.01 * t;
    (*transl)[t * 3 + 1] = -0.02 * t;
    (*transl)[t * 3 + 2] = 0.9;
  }
}

double max_abs_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double e = 0;
  for (size_t i = 0; i < a.size(); ++i) e = std::max(e, std::abs(a[i] - b[i]));
  return e;
}

}  // namespace

// A source that IS the SMPL body (other units and up axis) is reproduced: every bone direction
// is matched, the bone lengths are the same, so the joints agree up to the ground/origin shift.
TEST(Retarget, ReproducesSmplSource) {
  const auto rest = golden_rest();
  const int n = 40;
  std::vector<double> poses, transl;
  synth(n, &poses, &transl);
  const auto joints = motion::forward_kinematics(poses, transl, rest, n);
  data::RetargetOptions opts;
  opts.rest_joints = rest;
  opts.out_fps = 30;
  data::RetargetReport rep;
  const Motion m = data::retarget(as_source(joints, n, 30), smpl_table(), opts, &rep);
  ASSERT_EQ(m.n_frames, n);
  m.validate();
  EXPECT_NEAR(rep.scale, 0.01, 1e-9);
  // Undo the shift the retargeter applies (first pelvis XY at 0, lowest joint at z = 0).
  std::vector<double> expect = joints;
  double z_min = 1e9;
  for (size_t i = 2; i < expect.size(); i += 3) z_min = std::min(z_min, expect[i]);
  const double x0 = joints[0], y0 = joints[1];
  for (size_t i = 0; i < expect.size(); i += 3) {
    expect[i] -= x0;
    expect[i + 1] -= y0;
    expect[i + 2] -= z_min;
  }
  EXPECT_LT(max_abs_diff(m.joints, expect), 1e-9);
  for (int j = 0; j < kNumJoints; ++j) EXPECT_LT(rep.joint_error[j], 1e-9) << j;
  EXPECT_EQ(rep.upright_fraction, 1.0);
  EXPECT_NEAR(rep.foot_skate, rep.source_foot_skate, 1e-9);
  // trans is the pelvis (Motion's convention).
  for (int t = 0; t < n; ++t)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(m.trans[3 * t + c], m.joints[t * 72 + c], 1e-12);
}

// A source whose joints are not exactly SMPL's (longer arms, shorter legs) keeps our bone
// lengths and moves like the source within the proportion differences.
TEST(Retarget, KeepsBoneLengthsOfOtherProportions) {
  const auto rest = golden_rest();
  const int n = 30;
  std::vector<double> poses, transl;
  synth(n, &poses, &transl);
  std::vector<double> other = rest;
  for (int j : {16, 18, 20, 22}) other[3 * j] *= 1.2;  // left arm longer
  for (int j : {17, 19, 21, 23}) other[3 * j] *= 1.2;  // right arm longer
  for (int j : {4, 5, 7, 8, 10, 11}) other[3 * j + 2] *= 0.95;
  const auto joints = motion::forward_kinematics(poses, transl, other, n);
  data::RetargetOptions opts;
  opts.rest_joints = rest;
  opts.out_fps = 30;
  data::RetargetReport rep;
  const Motion m = data::retarget(as_source(joints, n, 30), smpl_table(), opts, &rep);
  for (int j = 1; j < kNumJoints; ++j) {
    const int p = motion::kSmplParents[j];
    const motion::Vec3 rj{rest[3 * j] - rest[3 * p], rest[3 * j + 1] - rest[3 * p + 1],
                          rest[3 * j + 2] - rest[3 * p + 2]};
    for (int t = 0; t < n; ++t) {
      const double* q = &m.joints[t * 72];
      const motion::Vec3 d{q[3 * j] - q[3 * p], q[3 * j + 1] - q[3 * p + 1],
                           q[3 * j + 2] - q[3 * p + 2]};
      ASSERT_NEAR(motion::norm(d), motion::norm(rj), 1e-9) << "bone " << j;
    }
  }
  // Arms are 20% longer in the source (~0.1 m at the wrist at rest, more when moving); the
  // rest of the body only differs by the 5% leg-length scale.
  for (int j = 0; j < kNumJoints; ++j) {
    const bool arm = j >= 16 || j == 13 || j == 14;
    EXPECT_LT(rep.joint_error[j], arm ? 0.3 : 0.06) << j;
  }
  EXPECT_GT(rep.joint_error[22], 1e-3);  // the longer arms do show
}

TEST(Retarget, ResamplesToTwentyFps) {
  const auto rest = golden_rest();
  const int n = 61;  // 1 s at 60 fps
  std::vector<double> poses, transl;
  synth(n, &poses, &transl);
  const auto joints = motion::forward_kinematics(poses, transl, rest, n);
  data::RetargetOptions opts;
  opts.rest_joints = rest;
  opts.out_fps = 60;
  const Motion native = data::retarget(as_source(joints, n, 60), smpl_table(), opts);
  opts.out_fps = 20;
  const Motion m = data::retarget(as_source(joints, n, 60), smpl_table(), opts);
  ASSERT_EQ(m.n_frames, 21);
  EXPECT_DOUBLE_EQ(m.fps, 20);
  double z_min = 1e9;
  for (size_t i = 2; i < m.joints.size(); i += 3) z_min = std::min(z_min, m.joints[i]);
  EXPECT_NEAR(z_min, 0.0, 1e-12) << "on the ground at the output rate";
  // Output frame k is source frame 3k (no interpolation needed there), up to the ground shift.
  double native_min = 1e9;
  for (int k = 0; k < m.n_frames; ++k)
    for (int j = 0; j < 24; ++j)
      native_min = std::min(native_min, native.joints[3 * k * 72 + 3 * j + 2]);
  for (int k = 0; k < m.n_frames; ++k)
    for (int i = 0; i < 72; ++i)
      ASSERT_NEAR(m.joints[k * 72 + i],
                  native.joints[3 * k * 72 + i] - (i % 3 == 2 ? native_min : 0.0), 1e-9);
  // Halfway between two frames the slerp lies between them.
  const Motion half = data::resample_motion(native, 120, rest);
  ASSERT_EQ(half.n_frames, 121);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(half.trans[3 + i], 0.5 * (native.trans[i] + native.trans[3 + i]), 1e-12);
}

// Every built-in table maps a rest-like source built with its own joint names (spine chains
// spread along the SMPL spine) to an upright body whose left side is SMPL's left (+X).
TEST(Retarget, BuiltInTablesMapLeftToLeft) {
  const auto rest = golden_rest();
  const int n = 3;
  std::vector<double> poses(n * 66, 0.0), transl(n * 3, 0.0);
  const auto joints = motion::forward_kinematics(poses, transl, rest, n);
  int checked = 0;
  for (const auto& name : data::retarget_table_names()) {
    const auto& table = data::retarget_table(name);
    data::SourceMotion s;
    s.n_frames = n;
    s.fps = 30;
    std::vector<motion::Vec3> pts;
    auto add = [&](const std::string& jn, const motion::Vec3& p) {
      for (const auto& existing : s.joint_names)
        if (existing == jn) return;
      s.joint_names.push_back(jn);
      pts.push_back(p);
    };
    auto joint = [&](int j) {
      return motion::Vec3{joints[3 * j], joints[3 * j + 1], joints[3 * j + 2]};
    };
    for (int j = 0; j < kNumJoints; ++j) {
      const auto& tg = table.joints[j];
      if (tg.chain.size() == 1) {
        add(tg.chain[0], joint(j));
      } else if (tg.chain.size() > 1) {
        const int spine[5] = {0, 3, 6, 9, 12};
        for (size_t k = 0; k < tg.chain.size(); ++k) {
          const double f = 4.0 * k / (tg.chain.size() - 1);
          const int a = static_cast<int>(std::floor(f)), b = std::min(a + 1, 4);
          add(tg.chain[k], joint(spine[a]) + (f - a) * (joint(spine[b]) - joint(spine[a])));
        }
      }
    }
    if (!table.head_top.empty()) add(table.head_top.chain[0], joint(15) + motion::Vec3{0, 0, 0.1});
    for (int t = 0; t < n; ++t)
      for (const auto& p : pts) {  // Z-up metres -> Y-up
        s.positions.push_back(p[0]);
        s.positions.push_back(p[2]);
        s.positions.push_back(-p[1]);
      }
    EXPECT_EQ(data::detect_retarget_table(s.joint_names), &table) << name;
    data::RetargetOptions opts;
    opts.rest_joints = rest;
    data::RetargetReport rep;
    const Motion m = data::retarget(s, table, opts, &rep);
    EXPECT_EQ(rep.upright_fraction, 1.0) << name;
    const double* q = &m.joints[0];
    EXPECT_GT(q[3 * 1], q[3 * 2]) << name << ": left hip at +X";
    EXPECT_GT(q[3 * 20], 0.3) << name << ": left wrist at +X";
    EXPECT_LT(q[3 * 21], -0.3) << name << ": right wrist at -X";
    EXPECT_LT(q[3 * 10 + 1], q[1]) << name << ": toes ahead (-Y)";
    ++checked;
  }
  EXPECT_GE(checked, 6);
}

TEST(Retarget, RejectsMissingJointByName) {
  data::SourceMotion s;
  s.joint_names = {"Hips"};
  s.n_frames = 2;
  s.fps = 30;
  s.positions.assign(6, 0.0);
  data::RetargetOptions opts;
  opts.rest_joints = golden_rest();
  try {
    data::retarget(s, data::retarget_table("bandai"), opts);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find("UpperLeg_L"), std::string::npos) << e.what();
  }
  EXPECT_THROW(data::retarget_table("nope"), Error);
}
