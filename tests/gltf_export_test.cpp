// GLB export: parse the bytes we wrote (GLB header, chunks, JSON), check the structure the spec
// and viewers need, and that composing the node transforms reproduces the motion's joints.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "io/gltf_writer.h"
#include "io/safetensors.h"
#include "motion/rotation.h"
#include "motion/skeleton.h"
#include "motion/synthetic_motion.h"
#include "stmc/error.h"
#include "test_support.h"

using namespace stmc;
using motion::Mat3;
using motion::Vec3;
using motion::operator*;
using motion::operator+;
using nlohmann::json;

namespace {

// In a function returning the error: a failed check returns a huge error after reporting.
#define EXPECT_OR_RETURN(a, b)     \
  do {                             \
    EXPECT_EQ(a, b);               \
    if (!((a) == (b))) return 1e9; \
  } while (0)

uint32_t u32(const std::string& s, size_t at) {
  uint32_t v = 0;
  for (int k = 3; k >= 0; --k) v = (v << 8) | static_cast<uint8_t>(s[at + k]);
  return v;
}

struct Glb {
  json doc;
  std::string bin;

  // The floats of a float accessor (tightly packed, as we write them).
  std::vector<float> floats(int accessor) const {
    const json& a = doc["accessors"][accessor];
    EXPECT_EQ(a["componentType"], 5126);
    const json& v = doc["bufferViews"][a["bufferView"].get<int>()];
    const std::map<std::string, size_t> width = {
        {"SCALAR", 1}, {"VEC3", 3}, {"VEC4", 4}, {"MAT4", 16}};
    const size_t n = a["count"].get<size_t>() * width.at(a["type"].get<std::string>());
    const size_t off = v["byteOffset"].get<size_t>() + a.value("byteOffset", size_t{0});
    EXPECT_LE(n * 4, v["byteLength"].get<size_t>());
    std::vector<float> out(n);
    std::memcpy(out.data(), bin.data() + off, n * 4);
    return out;
  }
};

Glb parse_glb(const std::string& s) {
  Glb g;
  EXPECT_GE(s.size(), 28u);
  EXPECT_EQ(u32(s, 0), 0x46546C67u);  // "glTF"
  EXPECT_EQ(u32(s, 4), 2u);
  EXPECT_EQ(u32(s, 8), s.size());
  const uint32_t jlen = u32(s, 12);
  EXPECT_EQ(u32(s, 16), 0x4E4F534Au);  // JSON
  EXPECT_EQ(jlen % 4, 0u);
  g.doc = json::parse(s.substr(20, jlen));
  const size_t b = 20 + jlen;
  const uint32_t blen = u32(s, b);
  EXPECT_EQ(u32(s, b + 4), 0x004E4942u);  // BIN
  EXPECT_EQ(blen % 4, 0u);
  EXPECT_EQ(b + 8 + blen, s.size());
  g.bin = s.substr(b + 8, blen);
  EXPECT_EQ(g.doc["buffers"][0]["byteLength"], blen);
  return g;
}

Mat3 quat_xyzw_to_matrix(const float* q) {
  return motion::quat_to_matrix({q[3], q[0], q[1], q[2]});
}

// Writes the GLB, checks its structure and returns the max over frames and the 22 joints of
// |FK of the nodes (rest translation + animated rotation) - motion.joints| (m).
double glb_fk_error(const Motion& m) {
  io::GltfWriteReport report;
  const Glb g = parse_glb(io::write_glb(m, &report));
  const json& d = g.doc;
  EXPECT_EQ(d["asset"]["version"], "2.0");

  // Node hierarchy = the SMPL tree: node j is joint j, its children those with parent j.
  const json& nodes = d["nodes"];
  EXPECT_OR_RETURN(nodes.size(), static_cast<size_t>(kNumBodyJoints + 1));
  std::array<int, kNumBodyJoints> parent;
  parent.fill(-1);
  for (int j = 0; j < kNumBodyJoints; ++j) {
    EXPECT_EQ(nodes[j]["name"], std::string(motion::kSmplJointNames[j]));
    for (int c : nodes[j].value("children", json::array())) parent[c] = j;
  }
  for (int j = 0; j < kNumBodyJoints; ++j) EXPECT_EQ(parent[j], motion::kSmplParents[j]) << j;
  EXPECT_EQ(d["scenes"][0]["nodes"], json::array({0, kNumBodyJoints}));
  EXPECT_EQ(d["skins"][0]["joints"].size(), static_cast<size_t>(kNumBodyJoints));

  // Mesh: POSITION min/max match the data; every vertex bound to one joint.
  const json& prim = d["meshes"][0]["primitives"][0];
  const int pos = prim["attributes"]["POSITION"];
  const auto p = g.floats(pos);
  const size_t nv = d["accessors"][pos]["count"];
  EXPECT_GT(nv, 100u);
  EXPECT_LT(nv, 5000u);
  for (int c = 0; c < 3; ++c) {
    float lo = 1e30f, hi = -1e30f;
    for (size_t i = 0; i < nv; ++i)
      lo = std::min(lo, p[3 * i + c]), hi = std::max(hi, p[3 * i + c]);
    EXPECT_EQ(d["accessors"][pos]["min"][c].get<float>(), lo);
    EXPECT_EQ(d["accessors"][pos]["max"][c].get<float>(), hi);
  }
  // Y-up: the figure is taller along Y than it is wide along X or deep along Z.
  const auto& mn = d["accessors"][pos]["min"];
  const auto& mx = d["accessors"][pos]["max"];
  EXPECT_GT(mx[1].get<double>() - mn[1].get<double>(), 1.3);
  EXPECT_LT(mx[2].get<double>() - mn[2].get<double>(), 0.8);
  for (const char* attr : {"NORMAL", "JOINTS_0", "WEIGHTS_0"})
    EXPECT_EQ(d["accessors"][prim["attributes"][attr].get<int>()]["count"], nv) << attr;

  // Animation: one sampler per joint rotation + the pelvis translation, T keys each.
  const json& anim = d["animations"][0];
  EXPECT_OR_RETURN(anim["samplers"].size(), static_cast<size_t>(kNumBodyJoints + 1));
  EXPECT_OR_RETURN(anim["channels"].size(), anim["samplers"].size());
  const int time_acc = anim["samplers"][0]["input"];
  const auto times = g.floats(time_acc);
  EXPECT_OR_RETURN(times.size(), static_cast<size_t>(m.n_frames));
  EXPECT_FLOAT_EQ(times[1] - times[0], static_cast<float>(1 / m.fps));
  EXPECT_EQ(d["accessors"][time_acc]["max"][0].get<float>(), times.back());
  std::vector<std::vector<float>> rot(kNumBodyJoints);
  std::vector<float> trans;
  for (const auto& ch : anim["channels"]) {
    const json& s = anim["samplers"][ch["sampler"].get<int>()];
    EXPECT_EQ(s["interpolation"], "LINEAR");
    EXPECT_EQ(s["input"], time_acc);
    const int node = ch["target"]["node"];
    if (ch["target"]["path"] == "translation") {
      EXPECT_EQ(node, 0);
      trans = g.floats(s["output"]);
    } else {
      EXPECT_EQ(ch["target"]["path"], "rotation");
      rot[node] = g.floats(s["output"]);
    }
  }
  EXPECT_OR_RETURN(trans.size(), static_cast<size_t>(3 * m.n_frames));

  // FK of the nodes (rest translation + animated rotation), mapped back to Z-up.
  double err = 0;
  for (int t = 0; t < m.n_frames; ++t) {
    std::array<Mat3, kNumBodyJoints> world_r;
    std::array<Vec3, kNumBodyJoints> world_p;
    for (int j = 0; j < kNumBodyJoints; ++j) {
      EXPECT_OR_RETURN(rot[j].size(), static_cast<size_t>(4 * m.n_frames));
      const float* q = &rot[j][4 * t];
      EXPECT_NEAR(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], 1.0, 1e-6);
      const Mat3 local = quat_xyzw_to_matrix(q);
      if (j == 0) {
        world_r[0] = local;
        world_p[0] = {trans[3 * t], trans[3 * t + 1], trans[3 * t + 2]};
      } else {
        const int par = motion::kSmplParents[j];
        const auto& tr = nodes[j]["translation"];
        world_r[j] = world_r[par] * local;
        world_p[j] = world_p[par] + world_r[par] * Vec3{tr[0], tr[1], tr[2]};
      }
      const Vec3 z{world_p[j][0], -world_p[j][2], world_p[j][1]};  // Y-up -> Z-up
      const double* want = &m.joints[(static_cast<size_t>(t) * kNumJoints + j) * 3];
      err = std::max(err, std::hypot(z[0] - want[0], z[1] - want[1], z[2] - want[2]));
    }
  }
  // float32 storage adds well under a millimetre to the fit's own error.
  EXPECT_LT(std::abs(err - report.max_joint_error_m), 1e-4);
  return err;
}

}  // namespace

TEST(GltfExport, DemoMotionsStructureAndFkWithin1cm) {
  for (const auto& name : motion::synthetic_motion_names()) {
    const Motion m = motion::make_synthetic_motion(name, 60);
    const double err = glb_fk_error(m);
    std::printf("[ gltf    ] demo %s: %d frames, node FK vs joints max error %.2e m\n",
                name.c_str(), m.n_frames, err);
    EXPECT_LT(err, 0.01) << name;
  }
}

// The golden decoded motions dec_pi.* (golden README §3) of every repr case: another source
// skeleton, so the file carries the fitted rotations (as the BVH does).
TEST(GltfExport, GoldenDecodedMotionsFkWithin1cm) {
  const auto index = nlohmann::json::parse(core::read_file(test::golden_path("repr_cases.json")));
  int n = 0;
  double worst = 0;
  for (const auto& c : index["cases"]) {
    const auto st = io::SafeTensors::load(test::golden_path(c["file"].get<std::string>()));
    Motion m;
    m.poses = st.get("dec_pi.poses").to_f64();
    m.trans = st.get("dec_pi.trans").to_f64();
    m.joints = st.get("dec_pi.joints").to_f64();
    m.n_frames = static_cast<int>(st.get("dec_pi.trans").shape[0]);
    const double err = glb_fk_error(m);
    EXPECT_LT(err, 0.01) << c["name"];
    worst = std::max(worst, err);
    ++n;
  }
  std::printf("[ golden  ] %d repr cases (dec_pi): max GLB node FK joint error %.3g m\n", n, worst);
  EXPECT_GT(n, 0) << "repr_cases.json lists no cases (repr_c*.safetensors would hold them)";
}

TEST(GltfExport, RejectsAnInvalidMotion) {
  Motion m = motion::make_synthetic_motion("walk", 10);
  m.joints.pop_back();
  EXPECT_THROW(io::write_glb(m), Error);
}
