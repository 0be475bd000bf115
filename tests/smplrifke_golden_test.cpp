// Conformance of the smplrifke encoder/decoder with the reference (golden README §3, §5).
// Cases are discovered from repr_cases.json and sampling_cases.json.
#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "io/safetensors.h"
#include "motion/smplrifke.h"
#include "motion_test_util.h"
#include "test_support.h"

using namespace stmc;
namespace rifke = stmc::motion::smplrifke;
using test::max_abs_diff;
using test::max_rotation_diff;

namespace {

nlohmann::json load_index(const std::string& name) {
  return nlohmann::json::parse(core::read_file(test::golden_path(name)));
}

struct DecodeErr {
  double poses = 0, trans = 0, joints = 0;
};

DecodeErr compare_decode(const rifke::SmplData& d, const io::SafeTensors& st,
                         const std::string& prefix) {
  DecodeErr e;
  e.poses = max_rotation_diff(d.poses, st.get(prefix + ".poses").to_f64());
  e.trans = max_abs_diff(d.trans, st.get(prefix + ".trans").to_f64());
  e.joints = max_abs_diff(d.joints, st.get(prefix + ".joints").to_f64());
  return e;
}

}  // namespace

// The golden README's tolerances (§3 table, the same for float32 and for us in double): feats
// 1e-5, feature 3 (Δheading) 1e-5 when computed in double or via atan2 as we do, decoded joints
// and trans 1e-5 m, decoded poses 1e-5 as rotation matrices. Not the worst error of today's
// cases: the reference computes feature 3 through a quaternion, which loses precision for small
// Δheading (README: 3.5e-4 rad in float32), so a new case may differ far more than these do.
constexpr double kFeatTol = 1e-5;
constexpr double kDecodeTol = 1e-5;
// §3: encode -> decode with the initial heading and offset gives the input back to <= 5e-12.
constexpr double kRoundTripTol = 1e-11;
// §5 table: joints decoded by the reference in float32 (extract_joints), atol 2e-3 m; the
// reference's own float32-vs-float64 deviation reaches 2.9e-4 m on other weights.
constexpr double kSampledJointsTol = 2e-3;

TEST(SmplRifkeGolden, EncodeDecodeMatchReference) {
  const auto index = load_index("repr_cases.json");
  int n = 0;
  double feat_err = 0, feat3_err = 0;
  DecodeErr worst[3];
  const char* prefixes[3] = {"dec_pi", "dec_0", "decp_pi"};
  for (const auto& c : index["cases"]) {
    const std::string name = c["name"];
    const auto st = io::SafeTensors::load(test::golden_path(c["file"].get<std::string>()));
    const int t = static_cast<int>(st.get("poses").shape[0]);
    ASSERT_EQ(t, c["T"].get<int>()) << name;

    const auto feats = rifke::encode(st.get("poses").to_f64(), st.get("joints").to_f64(), t);
    const auto gold = st.get("feats").to_f64();
    ASSERT_EQ(feats.size(), gold.size()) << name;
    double e = 0, e3 = 0;
    for (size_t i = 0; i < gold.size(); ++i) {
      const double d = std::abs(feats[i] - gold[i]);
      e = std::max(e, d);
      if (i % rifke::kNumFeats == rifke::kVelHeading) e3 = std::max(e3, d);
    }
    EXPECT_LE(e, kFeatTol) << name << " feats";
    feat_err = std::max(feat_err, e);
    feat3_err = std::max(feat3_err, e3);

    // Decode the golden features (not ours) so each half is checked on its own.
    const auto perturbed = st.get("feats_perturbed").to_f64();
    const rifke::SmplData dec[3] = {rifke::decode(gold, M_PI), rifke::decode(gold, 0.0),
                                    rifke::decode(perturbed, M_PI)};
    for (int k = 0; k < 3; ++k) {
      const DecodeErr de = compare_decode(dec[k], st, prefixes[k]);
      EXPECT_LE(de.poses, kDecodeTol) << name << " " << prefixes[k] << ".poses (as matrices)";
      EXPECT_LE(de.trans, kDecodeTol) << name << " " << prefixes[k] << ".trans";
      EXPECT_LE(de.joints, kDecodeTol) << name << " " << prefixes[k] << ".joints";
      worst[k].poses = std::max(worst[k].poses, de.poses);
      worst[k].trans = std::max(worst[k].trans, de.trans);
      worst[k].joints = std::max(worst[k].joints, de.joints);
    }
    ++n;
  }
  ASSERT_GT(n, 0) << "repr_cases.json lists no cases (repr_c*.safetensors would hold them)";
  std::printf("[ golden  ] %d repr cases: feats max err %.3g (feature 3: %.3g)\n", n, feat_err,
              feat3_err);
  for (int k = 0; k < 3; ++k)
    std::printf("[ golden  ] %s: poses (matrix) %.3g, trans %.3g, joints %.3g\n", prefixes[k],
                worst[k].poses, worst[k].trans, worst[k].joints);
}

// Encode -> decode with first_angle = the initial heading gives back the input joints once the
// ground and the initial pelvis XY are subtracted (README §3), and the input rotations.
TEST(SmplRifkeGolden, RoundTripWithInitialHeading) {
  const auto index = load_index("repr_cases.json");
  int n = 0;
  double joint_err = 0, rot_err = 0;
  for (const auto& c : index["cases"]) {
    const auto st = io::SafeTensors::load(test::golden_path(c["file"].get<std::string>()));
    const int t = static_cast<int>(st.get("poses").shape[0]);
    const auto poses = st.get("poses").to_f64();
    auto joints = st.get("joints").to_f64();
    const auto dec =
        rifke::decode(rifke::encode(poses, joints, t), c["initial_heading_rad"].get<double>());
    double ground = INFINITY;
    for (size_t i = 2; i < joints.size(); i += 3) ground = std::min(ground, joints[i]);
    const double x0 = joints[0], y0 = joints[1];
    for (size_t i = 0; i < joints.size(); i += 3) {
      joints[i] -= x0;
      joints[i + 1] -= y0;
      joints[i + 2] -= ground;
    }
    const double je = max_abs_diff(dec.joints, joints), re = max_rotation_diff(dec.poses, poses);
    EXPECT_LE(je, kRoundTripTol) << c["name"];
    EXPECT_LE(re, kRoundTripTol) << c["name"];
    joint_err = std::max(joint_err, je);
    rot_err = std::max(rot_err, re);
    ++n;
  }
  ASSERT_GT(n, 0) << "repr_cases.json lists no cases (repr_c*.safetensors would hold them)";
  std::printf("[ golden  ] %d repr round trips: joints max err %.3g m, rotations %.3g\n", n,
              joint_err, rot_err);
}

// The sampler's float32 x0_unnorm decoded with first_angle = pi (extract_joints) gives the
// golden joints. The reference decoded in float32, so the difference is its rounding over up to
// a few hundred frames of integration: README §5's joints tolerance, not today's worst error.
TEST(SmplRifkeGolden, DecodesSampledFeaturesLikeExtractJoints) {
  const auto index = load_index("sampling_cases.json");
  int n_cases = 0, n_seq_total = 0;
  double err = 0;
  for (const auto& c : index["cases"]) {
    if (!c.value("has_x0_unnorm", false)) continue;
    const auto st = io::SafeTensors::load(test::golden_path(c["file"].get<std::string>()));
    const auto& x0 = st.get("x0_unnorm");
    const auto x = x0.to_f32();  // [n_seq, n_frames, 205]
    const int n_frames = static_cast<int>(x0.shape[1]);
    const auto max_t = c["max_t"].get<std::vector<int>>();
    for (size_t i = 0; i < max_t.size(); ++i) {
      const float* f = x.data() + i * static_cast<size_t>(n_frames) * rifke::kNumFeats;
      const auto dec = rifke::decode(f, max_t[i]);  // default first angle: pi
      const double e = max_abs_diff(dec.joints, st.get("joints." + std::to_string(i)).to_f64());
      EXPECT_LE(e, kSampledJointsTol) << c["name"] << " joints." << i;
      err = std::max(err, e);
      ++n_seq_total;
    }
    ++n_cases;
  }
  ASSERT_GT(n_cases, 0) << "sampling_cases.json lists no case with has_x0_unnorm (a "
                           "samp_*.safetensors with x0_unnorm and joints.i would hold it)";
  std::printf("[ golden  ] %d sampling cases (%d sequences): decoded joints max err %.3g m\n",
              n_cases, n_seq_total, err);
}
