// Real BVH text through the BVH reader, the retargeter and the `stmc data build` command. The
// BVH files are written by the test: one per source skeleton layout, with that source's joint
// names, axes and channel orders, a figure in the SMPL rest pose that walks and turns left.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/file_util.h"
#include "data/bvh_source.h"
#include "data/dataset_builder.h"
#include "io/bvh_reader.h"
#include "motion/kinematics.h"
#include "motion/rest_pose.h"
#include "motion/smplrifke.h"
#include "stmc/error.h"
#include "test_support.h"

using namespace stmc;

namespace {

struct Layout {
  const char* table;
  const char* rot_order;  // of every joint's CHANNELS
  double units;           // per metre
};

// A flat BVH (every joint a child of the root, zero rotations except the root's) whose joints are
// the table's targets placed on the SMPL rest pose; names ending in "_end" become End Sites.
// The root walks forward (-Y in Z-up = +Z in the BVH's Y-up) and turns by `turn` rad about up.
std::string make_bvh(const Layout& lay, int n_frames, double turn) {
  const auto& table = data::retarget_table(lay.table);
  const auto rest = motion::rest_joints_from_lengths(motion::default_bone_lengths());
  std::vector<std::pair<std::string, motion::Vec3>> pts;  // Z-up metres
  auto add = [&](const std::string& n, motion::Vec3 p) {
    for (const auto& e : pts)
      if (e.first == n) return;
    pts.push_back({n, p});
  };
  auto joint = [&](int j) {
    return motion::Vec3{rest[3 * j], rest[3 * j + 1], rest[3 * j + 2] + 0.95};
  };
  add(table.joints[0].chain[0], joint(0));
  for (int j = 1; j < kNumJoints; ++j) {
    const auto& c = table.joints[j].chain;
    if (c.size() == 1) add(c[0], joint(j));
    if (c.size() > 1) {
      const int spine[5] = {0, 3, 6, 9, 12};
      for (size_t k = 0; k < c.size(); ++k) {
        const double f = 4.0 * k / (c.size() - 1);
        const int a = static_cast<int>(std::floor(f)), b = std::min(a + 1, 4);
        motion::Vec3 p;
        for (int d = 0; d < 3; ++d)
          p[d] = joint(spine[a])[d] + (f - a) * (joint(spine[b])[d] - joint(spine[a])[d]);
        add(c[k], p);
      }
    }
  }
  if (!table.head_top.empty())
    add(table.head_top.chain[0], motion::Vec3{joint(15)[0], joint(15)[1], joint(15)[2] + 0.1});
  // Z-up (x, y, z) -> Y-up (x, z, -y), in file units.
  auto yup = [&](const motion::Vec3& p) {
    return motion::Vec3{lay.units * p[0], lay.units * p[2], -lay.units * p[1]};
  };
  const auto root = yup(pts[0].second);
  std::ostringstream o;
  o.precision(9);
  const std::string rot = std::string(1, lay.rot_order[0]) + "rotation " + lay.rot_order[1] +
                          "rotation " + lay.rot_order[2] + "rotation";
  o << "HIERARCHY\r\nROOT " << pts[0].first << "\r\n{\r\n  OFFSET 0 0 0\r\n"
    << "  CHANNELS 6 Xposition Yposition Zposition " << rot << "\r\n";
  std::vector<std::string> written;
  int channels = 6;
  for (size_t i = 1; i < pts.size(); ++i) {
    const std::string& n = pts[i].first;
    if (n.size() > 4 && n.compare(n.size() - 4, 4, "_end") == 0) continue;
    const auto p = yup(pts[i].second);
    o << "  JOINT " << n << "\r\n  {\r\n    OFFSET " << p[0] - root[0] << " " << p[1] - root[1]
      << " " << p[2] - root[2] << "\r\n    CHANNELS 3 " << rot << "\r\n";
    channels += 3;
    for (const auto& e : pts)
      if (e.first == n + "_end") {
        const auto q = yup(e.second);
        o << "    End Site\r\n    {\r\n      OFFSET " << q[0] - p[0] << " " << q[1] - p[1] << " "
          << q[2] - p[2] << "\r\n    }\r\n";
      }
    o << "  }\r\n";
  }
  o << "}\r\nMOTION\r\nFrames: " << n_frames << "\r\nFrame Time: " << 1.0 / 30 << "\r\n";
  for (int t = 0; t < n_frames; ++t) {
    const double yaw = turn * t / (n_frames - 1) * 180 / M_PI;
    o << root[0] << " " << root[1] << " " << root[2] + lay.units * 0.03 * t;
    for (int c = 0; c < 3; ++c) o << " " << (lay.rot_order[c] == 'Y' ? yaw : 0.0);
    for (int k = 6; k < channels; ++k) o << " 0";
    o << "\r\n";
  }
  return o.str();
}

const Layout kLayouts[] = {{"bandai", "ZXY", 100},   {"accad", "ZXY", 100},
                           {"reactidle", "XYZ", 1},  {"iclone", "ZYX", 100},
                           {"cmu-asf", "ZYX", 17.7}, {"cmu-cgspeed", "ZYX", 17.7}};

}  // namespace

// Each layout's BVH, read by the BVH reader, retargets to an upright SMPL figure that walks
// forward and turns left by the root's yaw.
TEST(BvhRetarget, EverySourceLayoutWalksAndTurns) {
  const auto rest = motion::rest_joints_from_lengths(motion::default_bone_lengths());
  int n = 0;
  for (const auto& lay : kLayouts) {
    const auto bvh = io::parse_bvh(make_bvh(lay, 31, 1.0), lay.table);
    const auto src = data::source_motion_from_bvh(bvh);
    EXPECT_EQ(data::detect_retarget_table(src.joint_names), &data::retarget_table(lay.table))
        << lay.table;
    data::RetargetOptions o;
    o.rest_joints = rest;
    data::RetargetReport rep;
    const Motion m = data::retarget(src, data::retarget_table(lay.table), o, &rep);
    ASSERT_EQ(m.n_frames, 21) << lay.table;  // 1 s at 30 fps -> 20 fps
    EXPECT_EQ(rep.upright_fraction, 1.0) << lay.table;
    EXPECT_NEAR(rep.scale, 1.0 / lay.units, 0.05 / lay.units) << lay.table;
    const double* q = &m.joints[0];
    EXPECT_GT(q[3 * 20], 0.3) << lay.table << ": left wrist at +X";
    EXPECT_LT(q[3 * 21], -0.3) << lay.table;
    const auto feats = motion::smplrifke::encode(m);
    double turn = 0;
    for (int t = 0; t + 1 < m.n_frames; ++t) turn += feats[t * 205 + 3];
    EXPECT_NEAR(turn, 1.0, 0.02) << lay.table << ": a left turn of 1 rad";
    EXPECT_LT(feats[2], 0.0) << lay.table << ": walks forward (-Y of the heading frame)";
    ++n;
  }
  EXPECT_EQ(n, 6);
}

// `stmc data build` end to end on a tiny folder, and its refusal of a bad folder.
TEST(BvhRetarget, DataBuildCommand) {
  const std::string dir = test::temp_dir("data_cmd");
  const std::string mocap = dir + "/mocap", out = dir + "/out";
  std::filesystem::create_directories(mocap + "/bandai-namco/dataset/x/data");
  std::filesystem::create_directories(mocap + "/reactidle/genuine");
  const Layout& bandai = kLayouts[0];
  for (const char* stem :
       {"dataset-2_wave-left-hand_happy_001", "dataset-2_walk_normal_002", "dataset-1_bow_sad_003"})
    core::write_file_atomic(mocap + "/bandai-namco/dataset/x/data/" + stem + ".bvh",
                            make_bvh(bandai, 45, 0.0));
  core::write_file_atomic(mocap + "/reactidle/genuine/000_genuine.bvh",
                          make_bvh(kLayouts[2], 60, 0.0));
  const std::string cmd = "'" + test::stmc_binary() + "' data build --mocap '" + mocap +
                          "' --out '" + out + "' --captions 3 --reverse walk=walk_backwards > '" +
                          dir + "/log.txt' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << core::read_file(dir + "/log.txt");
  const auto index = nlohmann::json::parse(core::read_file(out + "/index.json"));
  EXPECT_EQ(index["clips"].size(), 10u);  // 4 clips + mirrors + the walk reversed, and its mirror
  EXPECT_EQ(index["summary"]["source_clips"], 4);
  EXPECT_EQ(index["summary"]["reversed_clips"], 1);
  EXPECT_TRUE(std::filesystem::exists(out + "/features.safetensors"));
  EXPECT_TRUE(std::filesystem::exists(out + "/stats.safetensors"));
  EXPECT_TRUE(std::filesystem::exists(out + "/test_clips.txt"));
  const std::string log = core::read_file(dir + "/log.txt");
  EXPECT_NE(log.find("wave (left)"), std::string::npos) << log;
  EXPECT_NE(log.find("walk_backwards (reversed walk)"), std::string::npos) << log;
  const std::string plain = "'" + test::stmc_binary() + "' data build --mocap '" + mocap +
                            "' --out '" + dir +
                            "/plain' --captions 3 > /dev/null";  // default: none
  ASSERT_EQ(std::system(plain.c_str()), 0);
  EXPECT_EQ(nlohmann::json::parse(core::read_file(dir + "/plain/index.json"))["clips"].size(), 8u);
  const std::string bad_rev = "'" + test::stmc_binary() + "' data build --mocap '" + mocap +
                              "' --out '" + dir + "/o3' --reverse walk > '" + dir +
                              "/rev.txt' 2>&1";
  EXPECT_EQ(WEXITSTATUS(std::system(bad_rev.c_str())), 2);
  EXPECT_NE(core::read_file(dir + "/rev.txt").find("--reverse: 'walk' is not ACTION=ACTION"),
            std::string::npos)
      << core::read_file(dir + "/rev.txt");
  EXPECT_FALSE(std::filesystem::exists(dir + "/o3/index.json"));
  const std::string bad = "'" + test::stmc_binary() + "' data build --mocap '" + dir +
                          "/out' --out '" + dir + "/o2' > /dev/null 2>&1";
  const int rc = std::system(bad.c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 2);
}
