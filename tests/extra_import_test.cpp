// The importers of ../shared/mocap-extra (issue 26): glTF/FBX through Assimp, DeepMimic JSON,
// the new retarget tables, rest-pose detection, labels and the stylized flag. Every file is
// written by the test (a glTF with an embedded buffer, an ASCII FBX, DeepMimic JSON); none is
// read from the data sets.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "data/captions.h"
#include "data/clip_index.h"
#include "data/clip_labels.h"
#include "data/dataset_builder.h"
#include "data/deepmimic_source.h"
#include "data/mocap_sources.h"
#include "data/retarget.h"
#include "data/scene_source.h"
#include "eval/benchmark.h"
#include "motion/rest_pose.h"
#include "motion/skeleton.h"
#include "stmc/error.h"
#include "test_support.h"

using namespace stmc;

namespace {

std::string base64(const std::string& in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) |
                       (static_cast<unsigned char>(in[i + 1]) << 8) |
                       static_cast<unsigned char>(in[i + 2]);
    for (int s = 18; s >= 0; s -= 6) out += k[(v >> s) & 63];
  }
  if (i < in.size()) {
    unsigned v = static_cast<unsigned char>(in[i]) << 16;
    if (i + 1 < in.size()) v |= static_cast<unsigned char>(in[i + 1]) << 8;
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += i + 1 < in.size() ? k[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

// A KayKit-named rig (Y-up, metres, facing +Z, left at +X) as a glTF with an embedded buffer.
// `arm_down_deg`: the rest angle of the arms below the horizontal (0: T-pose, 45: A-pose).
// Animation 0 "Walk": keys from 0.5 s to 1.5 s, the hips move 0.4 m forward and the left upper
// arm turns 90 degrees up about +Z (the arm points straight up). Animation 1 "T-Pose": one key.
// With `bin`, the buffer has no URI and its bytes go to *bin (a GLB's binary chunk).
std::string kaykit_gltf(double arm_down_deg, std::string* bin = nullptr) {
  using nlohmann::json;
  const double a = arm_down_deg * M_PI / 180;
  const double ax = std::cos(a), ay = -std::sin(a);
  struct N {
    std::string name;
    int parent;
    double x, y, z;
  };
  const std::vector<N> nodes = {
      {"root", -1, 0, 0, 0},
      {"hips", 0, 0, 1, 0},
      {"upperleg.l", 1, 0.1, -0.05, 0},
      {"lowerleg.l", 2, 0, -0.45, 0},
      {"foot.l", 3, 0, -0.45, 0},
      {"toes.l", 4, 0, -0.05, 0.12},
      {"upperleg.r", 1, -0.1, -0.05, 0},
      {"lowerleg.r", 6, 0, -0.45, 0},
      {"foot.r", 7, 0, -0.45, 0},
      {"toes.r", 8, 0, -0.05, 0.12},
      {"spine", 1, 0, 0.1, 0},
      {"chest", 10, 0, 0.2, 0},
      {"head", 11, 0, 0.25, 0},
      {"upperarm.l", 11, 0.18, 0.2, 0},
      {"lowerarm.l", 13, 0.28 * ax, 0.28 * ay, 0},
      {"wrist.l", 14, 0.25 * ax, 0.25 * ay, 0},
      {"hand.l", 15, 0.08 * ax, 0.08 * ay, 0},
      {"handslot.l", 16, 0.05, 0, 0},  // a weapon slot: ignored
      {"upperarm.r", 11, -0.18, 0.2, 0},
      {"lowerarm.r", 18, -0.28 * ax, 0.28 * ay, 0},
      {"wrist.r", 19, -0.25 * ax, 0.25 * ay, 0},
      {"hand.r", 20, -0.08 * ax, 0.08 * ay, 0},
  };
  json jn = json::array();
  for (size_t i = 0; i < nodes.size(); ++i) {
    json n = {{"name", nodes[i].name}, {"translation", {nodes[i].x, nodes[i].y, nodes[i].z}}};
    json children = json::array();
    for (size_t c = 0; c < nodes.size(); ++c)
      if (nodes[c].parent == static_cast<int>(i)) children.push_back(c);
    if (!children.empty()) n["children"] = children;
    jn.push_back(n);
  }
  // Buffer: times [0.5, 1.0, 1.5] | hips translations (3 x vec3) | arm rotations (3 x vec4) |
  // pose time [0] | pose translation (vec3).
  std::vector<float> f = {0.5f, 1.0f, 1.5f};
  for (float z : {0.0f, 0.2f, 0.4f})
    for (float v : {0.0f, 1.0f, z}) f.push_back(v);
  const float s = static_cast<float>(std::sin((M_PI / 2 + a) / 2));
  const float c = static_cast<float>(std::cos((M_PI / 2 + a) / 2));
  for (int k = 0; k < 3; ++k)
    for (float v : {0.0f, 0.0f, s, c}) f.push_back(v);  // x y z w: turn up about +Z
  f.push_back(0.0f);
  for (float v : {0.0f, 1.0f, 0.0f}) f.push_back(v);
  std::string bytes(f.size() * 4, '\0');
  std::memcpy(bytes.data(), f.data(), bytes.size());
  auto view = [](int offset, int length) {
    return json{{"buffer", 0}, {"byteOffset", offset}, {"byteLength", length}};
  };
  json doc = {
      {"asset", {{"version", "2.0"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes", jn},
      {"buffers",
       {{{"byteLength", bytes.size()},
         {"uri", "data:application/octet-stream;base64," + base64(bytes)}}}},
      {"bufferViews", {view(0, 12), view(12, 36), view(48, 48), view(96, 4), view(100, 12)}},
      {"accessors",
       {{{"bufferView", 0},
         {"componentType", 5126},
         {"count", 3},
         {"type", "SCALAR"},
         {"min", {0.5}},
         {"max", {1.5}}},
        {{"bufferView", 1}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}},
        {{"bufferView", 2}, {"componentType", 5126}, {"count", 3}, {"type", "VEC4"}},
        {{"bufferView", 3},
         {"componentType", 5126},
         {"count", 1},
         {"type", "SCALAR"},
         {"min", {0.0}},
         {"max", {0.0}}},
        {{"bufferView", 4}, {"componentType", 5126}, {"count", 1}, {"type", "VEC3"}}}},
      {"animations",
       {{{"name", "Walk"},
         {"samplers",
          {{{"input", 0}, {"output", 1}, {"interpolation", "LINEAR"}},
           {{"input", 0}, {"output", 2}, {"interpolation", "LINEAR"}}}},
         {"channels",
          {{{"sampler", 0}, {"target", {{"node", 1}, {"path", "translation"}}}},
           {{"sampler", 1}, {"target", {{"node", 13}, {"path", "rotation"}}}}}}},
        {{"name", "T-Pose"},
         {"samplers", {{{"input", 3}, {"output", 4}, {"interpolation", "LINEAR"}}}},
         {"channels", {{{"sampler", 0}, {"target", {{"node", 1}, {"path", "translation"}}}}}}}}},
  };
  if (bin) {
    doc["buffers"][0].erase("uri");
    *bin = bytes;
  }
  return doc.dump();
}

// A Quaternius-named armature as an ASCII FBX 7.4 (centimetres, Y-up, facing +Z, left at +X,
// arms down 84 degrees, a PoleTarget IK helper), with one stack "HumanArmature|Man_Walk" whose
// timeline is 5 s but whose only curve (Body's translation Z: 0, 20, 40 cm) has keys at 0.5,
// 1.0 and 1.5 s.
std::string quaternius_fbx() {
  struct N {
    const char* name;
    const char* parent;
    double x, y, z;
  };
  const std::vector<N> nodes = {
      {"HumanArmature", "", 0, 0, 0},
      {"Bone", "HumanArmature", 0, 0, 0},
      {"Body", "Bone", 0, 95, 0},
      {"Hips", "Body", 0, -5, 0},
      {"Abdomen", "Hips", 0, 15, 0},
      {"Torso", "Abdomen", 0, 15, 0},
      {"Neck", "Torso", 0, 25, 0},
      {"Head", "Neck", 0, 8, 0},
      {"Head_end", "Head", 0, 20, 0},
      {"Shoulder.L", "Torso", 8, 20, 0},
      {"UpperArm.L", "Shoulder.L", 10, 0, 0},
      {"LowerArm.L", "UpperArm.L", 3, -28, 0},
      {"Palm.L", "LowerArm.L", 3, -25, 0},
      {"Shoulder.R", "Torso", -8, 20, 0},
      {"UpperArm.R", "Shoulder.R", -10, 0, 0},
      {"LowerArm.R", "UpperArm.R", -3, -28, 0},
      {"Palm.R", "LowerArm.R", -3, -25, 0},
      {"UpperLeg.L", "Body", 10, -5, 0},
      {"LowerLeg.L", "UpperLeg.L", 0, -42, 0},
      {"LowerLeg.L_end", "LowerLeg.L", 0, -43, 0},
      {"UpperLeg.R", "Body", -10, -5, 0},
      {"LowerLeg.R", "UpperLeg.R", 0, -42, 0},
      {"LowerLeg.R_end", "LowerLeg.R", 0, -43, 0},
      {"Foot.L", "Bone", 10, 5, 0},
      {"Foot.L_end", "Foot.L", 0, 0, 12},
      {"Foot.R", "Bone", -10, 5, 0},
      {"Foot.R_end", "Foot.R", 0, 0, 12},
      {"PoleTarget.L", "Bone", 10, 50, 40},
  };
  const long long kTicks = 46186158000LL;  // FBX time units per second
  std::string objects, connections;
  auto id_of = [&](const std::string& n) {
    for (size_t i = 0; i < nodes.size(); ++i)
      if (n == nodes[i].name) return 1000 + static_cast<long long>(i);
    return 0LL;
  };
  for (const auto& n : nodes) {
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "\tModel: %lld, \"Model::%s\", \"LimbNode\" {\n\t\tVersion: 232\n"
                  "\t\tProperties70:  {\n\t\t\tP: \"Lcl Translation\", \"Lcl Translation\", "
                  "\"\", \"A\",%g,%g,%g\n\t\t}\n\t}\n",
                  id_of(n.name), n.name, n.x, n.y, n.z);
    objects += buf;
    connections += "\tC: \"OO\"," + std::to_string(id_of(n.name)) + "," +
                   std::to_string(*n.parent ? id_of(n.parent) : 0) + "\n";
  }
  objects +=
      "\tAnimationStack: 2001, \"AnimStack::HumanArmature|Man_Walk\", \"\" {\n"
      "\t\tProperties70:  {\n\t\t\tP: \"LocalStart\", \"KTime\", \"Time\", \"\",0\n"
      "\t\t\tP: \"LocalStop\", \"KTime\", \"Time\", \"\"," +
      std::to_string(5 * kTicks) +
      "\n\t\t}\n\t}\n"
      "\tAnimationLayer: 2002, \"AnimLayer::BaseLayer\", \"\" {\n\t}\n"
      "\tAnimationCurveNode: 2003, \"AnimCurveNode::T\", \"\" {\n\t\tProperties70:  {\n"
      "\t\t\tP: \"d|X\", \"Number\", \"\", \"A\",0\n"
      "\t\t\tP: \"d|Y\", \"Number\", \"\", \"A\",95\n"
      "\t\t\tP: \"d|Z\", \"Number\", \"\", \"A\",0\n\t\t}\n\t}\n"
      "\tAnimationCurve: 2004, \"AnimCurve::\", \"\" {\n\t\tDefault: 0\n"
      "\t\tKeyVer: 4008\n\t\tKeyTime: *3 {\n\t\t\ta: " +
      std::to_string(kTicks / 2) + "," + std::to_string(kTicks) + "," +
      std::to_string(3 * kTicks / 2) +
      "\n\t\t}\n\t\tKeyValueFloat: *3 {\n\t\t\ta: 0,20,40\n\t\t}\n"
      "\t\tKeyAttrFlags: *1 {\n\t\t\ta: 24836\n\t\t}\n"
      "\t\tKeyAttrDataFloat: *4 {\n\t\t\ta: 0,0,218434821,0\n\t\t}\n"
      "\t\tKeyAttrRefCount: *1 {\n\t\t\ta: 3\n\t\t}\n\t}\n";
  connections +=
      "\tC: \"OO\",2002,2001\n\tC: \"OO\",2003,2002\n"
      "\tC: \"OP\",2003,1002, \"Lcl Translation\"\n\tC: \"OP\",2004,2003, \"d|Z\"\n";
  return "; FBX 7.4.0 project file\nFBXHeaderExtension:  {\n\tFBXHeaderVersion: 1003\n"
         "\tFBXVersion: 7400\n}\nGlobalSettings:  {\n\tVersion: 1000\n\tProperties70:  {\n"
         "\t\tP: \"UpAxis\", \"int\", \"Integer\", \"\",1\n"
         "\t\tP: \"UpAxisSign\", \"int\", \"Integer\", \"\",1\n"
         "\t\tP: \"FrontAxis\", \"int\", \"Integer\", \"\",2\n"
         "\t\tP: \"FrontAxisSign\", \"int\", \"Integer\", \"\",1\n"
         "\t\tP: \"CoordAxis\", \"int\", \"Integer\", \"\",0\n"
         "\t\tP: \"CoordAxisSign\", \"int\", \"Integer\", \"\",1\n"
         "\t\tP: \"UnitScaleFactor\", \"double\", \"Number\", \"\",1\n"
         "\t\tP: \"TimeMode\", \"enum\", \"\", \"\",11\n"
         "\t\tP: \"CustomFrameRate\", \"double\", \"Number\", \"\",24\n\t}\n}\n"
         "Definitions:  {\n}\nObjects:  {\n" +
         objects + "}\nConnections:  {\n" + connections + "}\n";
}

std::vector<double> rest() {
  return motion::rest_joints_from_lengths(motion::default_bone_lengths());
}

motion::Vec3 joint(const std::vector<double>& joints, int t, int j) {
  const double* p = &joints[(static_cast<size_t>(t) * kNumJoints + j) * 3];
  return {p[0], p[1], p[2]};
}

int find(const std::vector<std::string>& names, const std::string& n) {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == n) return static_cast<int>(i);
  return -1;
}

// One DeepMimic frame: dt, root pos, root quat (w x y z), then identity joints and zero angles.
nlohmann::json deepmimic_frame(double dt, double x, double knee) {
  std::vector<double> f = {dt, x, 0.9, 0, 1, 0, 0, 0};
  for (int k = 0; k < 2; ++k) f.insert(f.end(), {1, 0, 0, 0});  // chest, neck
  for (int side = 0; side < 2; ++side) {
    f.insert(f.end(), {1, 0, 0, 0});  // hip
    f.push_back(knee);                // knee
    f.insert(f.end(), {1, 0, 0, 0});  // ankle
    f.insert(f.end(), {1, 0, 0, 0});  // shoulder
    f.push_back(0);                   // elbow
  }
  return f;
}

}  // namespace

TEST(SceneSource, GltfKeyRangeIsTheKeysNotTheTimeline) {
  const auto info = data::inspect_scene_memory(kaykit_gltf(0), "gltf");
  ASSERT_EQ(info.clips.size(), 2u);
  EXPECT_EQ(info.clips[0].name, "Walk");
  EXPECT_NEAR(info.clips[0].start_s, 0.5, 1e-6);
  EXPECT_NEAR(info.clips[0].end_s, 1.5, 1e-6);
  EXPECT_EQ(info.clips[1].name, "T-Pose");
  EXPECT_EQ(info.clips[1].start_s, info.clips[1].end_s);  // a single pose
  EXPECT_GE(find(info.joint_names, "handslot.l"), 0);

  const auto m = data::load_scene_clip_memory(kaykit_gltf(0), "gltf", 0, 20.0);
  EXPECT_EQ(m.n_frames, 21);  // 1 s at 20 fps, both ends
  EXPECT_EQ(m.fps, 20.0);
  const int hips = find(m.joint_names, "hips");
  const size_t j = m.joint_names.size();
  // Frame 5 is t = 0.75 s: halfway between the keys at 0.5 s (z 0) and 1.0 s (z 0.2).
  EXPECT_NEAR(m.positions[(5 * j + hips) * 3 + 2], 0.1, 1e-5);
  EXPECT_NEAR(m.positions[(20 * j + hips) * 3 + 2], 0.4, 1e-5);
  EXPECT_NEAR(m.rest_positions[hips * 3 + 1], 1.0, 1e-6);
}

TEST(SceneSource, AsciiFbxStackKeyRangeTableAndRestPose) {
  const std::string fbx = quaternius_fbx();
  const auto info = data::inspect_scene_memory(fbx, "fbx");
  ASSERT_EQ(info.clips.size(), 1u);
  EXPECT_EQ(info.clips[0].name, "HumanArmature|Man_Walk");
  EXPECT_NEAR(info.clips[0].file_seconds, 5.0, 1e-6);  // the stack's timeline ...
  EXPECT_NEAR(info.clips[0].start_s, 0.5, 1e-6);       // ... is not the clip: its keys are
  EXPECT_NEAR(info.clips[0].end_s, 1.5, 1e-6);
  const auto m = data::load_scene_clip_memory(fbx, "fbx", 0, 20.0);
  EXPECT_EQ(m.n_frames, 21);
  const data::RetargetTable* t = data::detect_retarget_table(m.joint_names);
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->name, "quaternius");
  const auto rp = data::check_rest_pose(m, *t);
  EXPECT_EQ(rp.kind, "arms down");
  EXPECT_NEAR(rp.left_deg, std::atan2(28.0, 3.0) * 180 / M_PI, 1e-3);
  data::ClipLabel label;
  ASSERT_TRUE(data::extra_clip_label("quaternius", info.clips[0].name, &label));
  EXPECT_EQ(label.actions.at(0).action, "walk");
  // Retargeted: upright, left at +X, 40 cm forward (-Y) scaled to our legs (source 85 cm).
  data::RetargetOptions o;
  o.rest_joints = rest();
  const Motion out = data::retarget(m, *t, o);
  const auto& r = o.rest_joints;
  const double leg = std::hypot(r[3] - r[12], r[4] - r[13], r[5] - r[14]) +
                     std::hypot(r[12] - r[21], r[13] - r[22], r[14] - r[23]);
  const auto p0 = joint(out.joints, 0, 0), p1 = joint(out.joints, 20, 0);
  EXPECT_NEAR(p1[1] - p0[1], -0.4 * leg / 0.85, 1e-4);
  EXPECT_NEAR(p1[0] - p0[0], 0.0, 1e-6);
  EXPECT_GT(joint(out.joints, 0, 15)[2], joint(out.joints, 0, 0)[2]);
  EXPECT_GT(joint(out.joints, 0, 1)[0], joint(out.joints, 0, 2)[0]);
}

TEST(SceneSource, KayKitTableAndRetargetedWristByHand) {
  const auto m = data::load_scene_clip_memory(kaykit_gltf(0), "gltf", 0, 20.0);
  const data::RetargetTable* t = data::detect_retarget_table(m.joint_names);
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->name, "kaykit");
  data::RetargetOptions o;
  o.rest_joints = rest();
  const Motion out = data::retarget(m, *t, o);
  ASSERT_EQ(out.n_frames, 21);
  // The source's left arm points straight up: the SMPL left wrist is the SMPL left shoulder
  // plus our upper-arm and forearm lengths straight up (+Z).
  const auto& r = o.rest_joints;
  auto len = [&](int a, int b) {
    return std::sqrt(std::pow(r[3 * a] - r[3 * b], 2) + std::pow(r[3 * a + 1] - r[3 * b + 1], 2) +
                     std::pow(r[3 * a + 2] - r[3 * b + 2], 2));
  };
  for (int f : {0, 10, 20}) {
    const auto sh = joint(out.joints, f, 16), wr = joint(out.joints, f, 20);
    EXPECT_NEAR(wr[0], sh[0], 1e-6);
    EXPECT_NEAR(wr[1], sh[1], 1e-6);
    EXPECT_NEAR(wr[2], sh[2] + len(16, 18) + len(18, 20), 1e-6);
    // Left is left: the left hip at larger X than the right (the body faces -Y, SMPL's rest).
    EXPECT_GT(joint(out.joints, f, 1)[0], joint(out.joints, f, 2)[0]);
  }
  // It moves 0.4 m forward, scaled by SMPL leg length / source leg length (0.45 + 0.45 m).
  const auto p0 = joint(out.joints, 0, 0), p1 = joint(out.joints, 20, 0);
  EXPECT_NEAR(std::hypot(p1[0] - p0[0], p1[1] - p0[1]), 0.4 * (len(1, 4) + len(4, 7)) / 0.9, 1e-6);
  EXPECT_LT(p1[1] - p0[1], 0);  // forward is -Y
}

TEST(SceneSource, RestPoseDetectedNotAssumed) {
  const auto* table = &data::retarget_table("kaykit");
  const auto t_pose = data::load_scene_clip_memory(kaykit_gltf(0), "gltf", 0, 20.0);
  const auto a_pose = data::load_scene_clip_memory(kaykit_gltf(45), "gltf", 0, 20.0);
  const auto ct = data::check_rest_pose(t_pose, *table);
  const auto ca = data::check_rest_pose(a_pose, *table);
  EXPECT_EQ(ct.kind, "T-pose");
  EXPECT_NEAR(ct.arm_angle_deg, 0.0, 1e-6);
  EXPECT_EQ(ca.kind, "A-pose");
  EXPECT_NEAR(ca.left_deg, 45.0, 1e-4);
  EXPECT_NEAR(ca.right_deg, 45.0, 1e-4);
  // Both rigs raise the left arm straight up in the animation: retargeting matches directions,
  // so the A-pose rig's result equals the T-pose rig's (the rest pose is compensated).
  data::RetargetOptions o;
  o.rest_joints = rest();
  const Motion mt = data::retarget(t_pose, *table, o), ma = data::retarget(a_pose, *table, o);
  ASSERT_EQ(mt.n_frames, ma.n_frames);
  for (int f = 0; f < mt.n_frames; ++f)
    for (int j : {16, 18, 20})
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(joint(mt.joints, f, j)[c], joint(ma.joints, f, j)[c], 1e-6);
  // Arms down (DeepMimic's zero pose) and arms up.
  data::SourceMotion dm = data::parse_deepmimic_motion(
      nlohmann::json{{"Frames", {deepmimic_frame(0.1, 0, 0), deepmimic_frame(0, 0, 0)}}}.dump(),
      "<test>", 20.0);
  EXPECT_EQ(data::check_rest_pose(dm, data::retarget_table("deepmimic")).kind, "arms down");
}

TEST(SceneSource, BadFilesNameTheFile) {
  try {
    data::inspect_scene_memory("this is not a scene", "gltf");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kFormat);
    EXPECT_NE(std::string(e.what()).find("<memory>.gltf"), std::string::npos) << e.what();
  }
  try {
    data::inspect_scene("/nonexistent/clip.fbx");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kIo);
    EXPECT_NE(std::string(e.what()).find("/nonexistent/clip.fbx"), std::string::npos);
  }
  try {
    data::load_scene_clip_memory(kaykit_gltf(0), "gltf", 5, 20.0);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no animation 5"), std::string::npos) << e.what();
  }
}

TEST(DeepMimicSource, LayoutQuaternionOrderAndUnevenDt) {
  // Frames at t = 0, 0.5, 0.75 (dts 0.5, 0.25, 0): 16 frames at 20 fps; the root moves in x.
  auto frames = nlohmann::json::array();
  frames.push_back(deepmimic_frame(0.5, 0.0, -M_PI / 2));
  frames.push_back(deepmimic_frame(0.25, 1.0, -M_PI / 2));
  frames.push_back(deepmimic_frame(0.0, 2.0, -M_PI / 2));
  // Frame 2's root turns 90 degrees about +Y: (w, x, y, z) = (cos 45, 0, sin 45, 0).
  frames[2][4] = std::cos(M_PI / 4);
  frames[2][6] = std::sin(M_PI / 4);
  const auto m = data::parse_deepmimic_motion(
      nlohmann::json{{"Loop", "none"}, {"Frames", frames}}.dump(), "<test>", 20.0);
  ASSERT_EQ(m.n_frames, 16);
  const size_t j = m.joint_names.size();
  auto p = [&](int t, const std::string& n) {
    const int i = find(m.joint_names, n);
    EXPECT_GE(i, 0) << n;
    const double* q = &m.positions[(t * j + i) * 3];
    return motion::Vec3{q[0], q[1], q[2]};
  };
  EXPECT_NEAR(p(10, "root")[0], 1.0, 1e-9);  // t = 0.5 s: the second key
  EXPECT_NEAR(p(5, "root")[0], 0.5, 1e-9);   // t = 0.25 s: halfway
  EXPECT_NEAR(p(15, "root")[0], 2.0, 1e-9);  // t = 0.75 s: the last key
  // Knee at -90 degrees about Z: the ankle is 0.40987 m behind (-X) the knee, at its height.
  const auto knee = p(0, "right_knee"), ankle = p(0, "right_ankle");
  EXPECT_NEAR(ankle[0] - knee[0], -0.40987, 1e-9);
  EXPECT_NEAR(ankle[1] - knee[1], 0.0, 1e-9);
  // The right hip at +Z, turned to +X by the last frame's root quaternion (w first).
  EXPECT_NEAR(p(0, "right_hip")[2] - p(0, "root")[2], 0.084887, 1e-9);
  EXPECT_NEAR(p(15, "right_hip")[0] - p(15, "root")[0], 0.084887, 1e-9);
  // The DeepMimic table maps it onto an upright SMPL body.
  data::RetargetOptions o;
  o.rest_joints = rest();
  const Motion out = data::retarget(m, data::retarget_table("deepmimic"), o);
  EXPECT_GT(joint(out.joints, 0, 15)[2], joint(out.joints, 0, 0)[2]);
}

TEST(DeepMimicSource, BadFilesNameTheFieldAndFrame) {
  auto expect_error = [](const std::string& text, const std::string& what) {
    try {
      data::parse_deepmimic_motion(text, "kick.txt", 20.0);
      ADD_FAILURE() << "no error for " << text.substr(0, 60);
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kFormat);
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("kick.txt"), std::string::npos) << e.what();
    }
  };
  expect_error("{\"Loop\": 1", "JSON");
  expect_error("{\"Loop\": \"none\"}", "no \"Frames\"");
  auto short_frame = deepmimic_frame(0.1, 0, 0);
  short_frame.erase(short_frame.end() - 1);
  expect_error(nlohmann::json{{"Frames", {deepmimic_frame(0.1, 0, 0), short_frame}}}.dump(),
               "Frames[1] has 43 values, expected 44");
  auto text_value = deepmimic_frame(0.1, 0, 0);
  text_value[2] = "high";
  expect_error(nlohmann::json{{"Frames", {text_value}}}.dump(), "Frames[0][2] (root y)");
  auto zero_quat = deepmimic_frame(0.1, 0, 0);
  for (int c = 8; c < 12; ++c) zero_quat[c] = 0;
  expect_error(nlohmann::json{{"Frames", {zero_quat}}}.dump(), "chest quaternion");
  auto negative = deepmimic_frame(-0.1, 0, 0);
  expect_error(nlohmann::json{{"Frames", {negative}}}.dump(), "(dt) is negative");
}

TEST(ExtraLabels, ClipNamesToActions) {
  data::ClipLabel l;
  ASSERT_TRUE(data::extra_clip_label("quaternius", "HumanArmature|Man_Clapping", &l));
  EXPECT_EQ(l.actions.at(0).action, "clap");
  ASSERT_TRUE(data::extra_clip_label("quaternius", "CowBoyArmature|11Point", &l));
  EXPECT_EQ(l.actions.at(0).action, "point");
  EXPECT_EQ(l.actions.at(0).side, data::Side::kUnknown);
  ASSERT_TRUE(data::extra_clip_label("quaternius", "RobotArmature|Robot_ThumbsUp", &l));
  EXPECT_EQ(l.actions.at(0).action, "thumbs_up");
  ASSERT_TRUE(data::extra_clip_label("kaykit", "Jump_Full_Long", &l));
  EXPECT_EQ(l.actions.at(0).action, "jump");
  ASSERT_TRUE(data::extra_clip_label("animdraw", "jumping jacks", &l));
  EXPECT_EQ(l.actions.at(0).action, "jumping_jacks");
  ASSERT_TRUE(data::extra_clip_label("deepmimic", "kick (spin kick)", &l));
  EXPECT_EQ(l.actions.at(0).action, "kick");
  EXPECT_FALSE(data::extra_clip_label("kaykit", "T-Pose", &l));
  EXPECT_FALSE(data::extra_clip_label("deepmimic", "backflip", &l));
  // Every action the mapping gives has captions.
  for (const char* n : {"clapping", "sitting", "standing", "thumbsup", "yes", "no", "dodge", "roll",
                        "throw", "pickup", "death",
                        "martial arts kata (punches, kicks, "
                        "blocks mixed)"}) {
    ASSERT_TRUE(data::extra_clip_label("x", n, &l)) << n;
    ASSERT_TRUE(data::is_caption_action(l.actions[0].action)) << n;
  }
}

TEST(ExtraCaptions, ImperativeMttPhrasingAndBodyParts) {
  const auto all = data::render_all_templates();
  auto has = [&](const std::string& t) {
    return std::find(all.begin(), all.end(), t) != all.end();
  };
  for (const char* t :
       {"clap your hands", "claps the hands", "applause", "sit down", "stand up", "jumping jacks",
        "throw something with left hand", "dodge a hit to his head", "give a thumbs up", "nod",
        "shake your head", "point with his right hand", "jump forward", "punch with the left hand"})
    EXPECT_TRUE(has(t)) << t;
  EXPECT_FALSE(has("applauses"));
  // Without the extra actions (a vocabulary of data that lacks them) and the actions one by one.
  const auto base = data::render_all_templates(false);
  EXPECT_EQ(std::find(base.begin(), base.end(), "clap your hands"), base.end());
  EXPECT_NE(std::find(base.begin(), base.end(), "jump forward"), base.end());
  const auto claps = data::render_action_templates("clap");
  EXPECT_NE(std::find(claps.begin(), claps.end(), "applause"), claps.end());
  EXPECT_TRUE(data::is_extra_action("jumping_jacks"));
  EXPECT_FALSE(data::is_extra_action("jump"));
  using data::ClipLabel;
  auto parts = [](const std::string& action, data::Side side) {
    ClipLabel l;
    l.actions.push_back({action, side, 0});
    return data::label_body_parts(l);
  };
  const BodyPartSet arms = body_part_bit(BodyPart::kLeftArm) | body_part_bit(BodyPart::kRightArm);
  EXPECT_EQ(parts("clap", data::Side::kNone), arms);
  EXPECT_EQ(parts("sit_down", data::Side::kNone),
            body_part_bit(BodyPart::kLegs) | body_part_bit(BodyPart::kSpine));
  EXPECT_EQ(parts("jumping_jacks", data::Side::kNone),
            arms | body_part_bit(BodyPart::kLegs) | body_part_bit(BodyPart::kSpine));
  EXPECT_EQ(parts("throw", data::Side::kLeft), body_part_bit(BodyPart::kLeftArm));
  EXPECT_EQ(parts("nod", data::Side::kNone), body_part_bit(BodyPart::kHead));
  // Fixed texts have no subject or style; every caption of a clip carries the action's parts.
  // The MTT texts are among the captions of every clip of an extra action.
  auto captions_of = [](const std::string& action, data::Side side) {
    ClipLabel l;
    l.actions.push_back({action, side, 0});
    std::vector<std::string> v;
    for (const auto& c : data::make_captions(l, 3, 6)) v.push_back(c.text);
    return v;
  };
  auto contains = [](const std::vector<std::string>& v, const std::string& t) {
    return std::find(v.begin(), v.end(), t) != v.end();
  };
  EXPECT_TRUE(contains(captions_of("clap", data::Side::kNone), "applause"));
  EXPECT_TRUE(contains(captions_of("clap", data::Side::kNone), "clap your hands"));
  EXPECT_TRUE(contains(captions_of("sit_down", data::Side::kNone), "sit down"));
  EXPECT_TRUE(contains(captions_of("jumping_jacks", data::Side::kNone), "jumping jacks"));
  EXPECT_TRUE(contains(captions_of("dodge", data::Side::kNone), "dodge a hit to his head"));
  EXPECT_TRUE(
      contains(captions_of("throw", data::Side::kRight), "throw something with right hand"));
  EXPECT_EQ(captions_of("clap", data::Side::kNone).size(), 6u);
  ClipLabel l;
  l.actions.push_back({"clap", data::Side::kNone, 0});
  l.style = "happy";
  for (const auto& c : data::make_captions(l, 7, 20)) {
    EXPECT_EQ(c.parts, arms);
    if (c.text.find("applause") != std::string::npos && c.text.find("round") == std::string::npos) {
      EXPECT_EQ(c.text, "applause");
    }
  }
}

TEST(ExtraSources, ScanBuildAndStylizedWeight) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "stmc_extra_import_test";
  fs::remove_all(dir);
  fs::create_directories(dir / "deepmimic-mit" / "deepmimic" / "data" / "motions");
  auto frames = nlohmann::json::array();
  for (int k = 0; k < 31; ++k) frames.push_back(deepmimic_frame(k < 30 ? 0.05 : 0, 0.02 * k, -0.3));
  core::write_file_atomic(
      (dir / "deepmimic-mit/deepmimic/data/motions/humanoid3d_kick.txt").string(),
      nlohmann::json{{"Loop", "none"}, {"Frames", frames}}.dump());
  core::write_file_atomic((dir / "deepmimic-mit/deepmimic/labels.json").string(),
                          R"({"data/motions/humanoid3d_kick.txt": {"action": "kick"},
                              "data/motions/humanoid3d_flip.txt": {"action": "backflip"},
                              "_source": {"license": "MIT"}})");
  const auto scan = data::scan_mocap_dir(dir.string());
  ASSERT_EQ(scan.clips.size(), 1u);
  const auto& c = scan.clips[0];
  EXPECT_EQ(c.id, "deepmimic/humanoid3d_kick");
  EXPECT_EQ(c.format, "deepmimic");
  EXPECT_EQ(c.table, "deepmimic");
  EXPECT_FALSE(c.stylized);
  bool noted = false;
  for (const auto& n : scan.notes) noted = noted || n.find("backflip") != std::string::npos;
  EXPECT_TRUE(noted);

  // The same clip as if artist-made: index.json marks it and gives it the weight.
  auto clips = scan.clips;
  clips[0].stylized = true;
  data::DatasetBuildOptions o;
  o.rest_joints = rest();
  o.out_dir = (dir / "out").string();
  o.stylized_weight = 0.25;
  const auto sum = data::build_dataset(clips, o, data::ClipLoader([](const data::ClipSource& s) {
                                         return data::load_clip_motion(s, 20.0);
                                       }));
  EXPECT_EQ(sum.source_clips, 1);
  EXPECT_EQ(sum.stylized_clips, 1);
  ASSERT_EQ(sum.rest_poses.count("deepmimic/humanoid3d_kick"), 1u);
  EXPECT_EQ(sum.rest_poses.at("deepmimic/humanoid3d_kick").rfind("arms down", 0), 0u);
  const auto index = nlohmann::json::parse(core::read_file((dir / "out/index.json").string()));
  ASSERT_EQ(index["clips"].size(), 2u);  // with its mirror
  for (const auto& jc : index["clips"]) {
    EXPECT_EQ(jc["stylized"], true);
    EXPECT_DOUBLE_EQ(jc["weight"].get<double>(), 0.25);
  }
  // The reader gives them to the trainer; kick has one clip, so it is train-only and a kick
  // text is not covered by the benchmark (no test clip).
  const auto ix = data::ClipIndex::load((dir / "out").string());
  ASSERT_EQ(ix.clips.size(), 2u);
  EXPECT_TRUE(ix.clips[0].stylized);
  EXPECT_DOUBLE_EQ(ix.clips[0].weight, 0.25);
  EXPECT_EQ(ix.clips[0].split, "train");
  std::string kick_caption;
  for (const auto& cap : ix.clips[0].captions) kick_caption = cap.text;
  const auto cov = eval::text_coverage(ix, {{kick_caption, body_part_bit(BodyPart::kLegs)}}, 200);
  ASSERT_EQ(cov.size(), 1u);
  EXPECT_FALSE(cov[0].covered());
  EXPECT_EQ(cov[0].reason(), "no test clip of \"kick\"");

  // A stylized walk that stays in place (a game cycle) is skipped; one that moves is kept.
  auto walk_clip = [&](const std::string& name, double step) {
    auto f = nlohmann::json::array();
    for (int k = 0; k < 31; ++k) f.push_back(deepmimic_frame(k < 30 ? 0.05 : 0, step * k, -0.3));
    const std::string path = (dir / (name + ".txt")).string();
    core::write_file_atomic(path, nlohmann::json{{"Frames", f}}.dump());
    data::ClipSource w{"quaternius/x/" + name, "quaternius", path, "deepmimic", {}};
    w.format = "deepmimic";
    w.stylized = true;
    w.label.source = "quaternius";
    w.label.actions.push_back({"walk", data::Side::kNone, 0});
    return w;
  };
  data::DatasetBuildOptions dry;
  dry.rest_joints = rest();
  const auto walks = data::build_dataset(
      {walk_clip("in_place", 0.0), walk_clip("moving", 0.05)}, dry,
      data::ClipLoader([](const data::ClipSource& s) { return data::load_clip_motion(s, 20.0); }));
  EXPECT_EQ(walks.source_clips, 1);
  EXPECT_EQ(walks.skipped, 1);
  bool in_place_noted = false;
  for (const auto& n : walks.notes)
    in_place_noted = in_place_noted || (n.find("quaternius/x/in_place") != std::string::npos &&
                                        n.find("in-place walk cycle") != std::string::npos);
  EXPECT_TRUE(in_place_noted);
  fs::remove_all(dir);
}

// `stmc data check --probes` and `stmc data build` on a folder of a DeepMimic set and a KayKit
// GLB written by the test.
TEST(ExtraSources, DataCommands) {
  STMC_SKIP_WITHOUT_STMC_BINARY();
  const std::string dir = test::temp_dir("extra_data_cmd");
  const std::string mocap = dir + "/mocap";
  std::filesystem::create_directories(mocap + "/deepmimic-mit/deepmimic/data/motions");
  std::filesystem::create_directories(mocap + "/kaykit-cc0/Animations");
  auto frames = nlohmann::json::array();
  for (int k = 0; k < 31; ++k) frames.push_back(deepmimic_frame(k < 30 ? 0.05 : 0, 0.0, -0.2));
  core::write_file_atomic(mocap + "/deepmimic-mit/deepmimic/data/motions/humanoid3d_kick.txt",
                          nlohmann::json{{"Loop", "none"}, {"Frames", frames}}.dump());
  core::write_file_atomic(mocap + "/deepmimic-mit/deepmimic/labels.json",
                          R"({"data/motions/humanoid3d_kick.txt": {"action": "kick"}})");
  // The glTF above as a GLB: header, the JSON chunk (padded with spaces), the binary chunk.
  std::string bin;
  std::string json = kaykit_gltf(0, &bin);
  while (json.size() % 4) json += ' ';
  while (bin.size() % 4) bin += '\0';
  auto u32 = [](uint32_t v) {
    std::string s(4, '\0');
    for (int i = 0; i < 4; ++i) s[i] = static_cast<char>((v >> (8 * i)) & 0xff);
    return s;
  };
  const std::string glb = "glTF" + u32(2) +
                          u32(static_cast<uint32_t>(12 + 8 + json.size() + 8 + bin.size())) +
                          u32(static_cast<uint32_t>(json.size())) + "JSON" + json +
                          u32(static_cast<uint32_t>(bin.size())) + std::string("BIN\0", 4) + bin;
  core::write_file_atomic(mocap + "/kaykit-cc0/Animations/Rig_Test.glb", glb);

  const std::string check = "'" + test::stmc_binary() + "' data check --mocap '" + mocap +
                            "' --probes > '" + dir + "/check.txt' 2>&1";
  ASSERT_EQ(std::system(check.c_str()), 0) << core::read_file(dir + "/check.txt");
  const std::string log = core::read_file(dir + "/check.txt");
  EXPECT_NE(log.find("new-action probes on the retargeted source clips"), std::string::npos) << log;
  EXPECT_NE(log.find("| kick / deepmimic | 1 | 0 |"), std::string::npos) << log;  // no kick
  EXPECT_NE(log.find("kaykit/Rig_Test/T-Pose: a single frame"), std::string::npos) << log;
  EXPECT_NE(log.find("kaykit/Rig_Test: T-pose"), std::string::npos) << log;

  const std::string build = "'" + test::stmc_binary() + "' data build --mocap '" + mocap +
                            "' --out '" + dir + "/out' --stylized-weight 0.3 > '" + dir +
                            "/build.txt' 2>&1";
  ASSERT_EQ(std::system(build.c_str()), 0) << core::read_file(dir + "/build.txt");
  const auto index = nlohmann::json::parse(core::read_file(dir + "/out/index.json"));
  int stylized = 0;
  for (const auto& c : index["clips"]) {
    if (!c.value("stylized", false)) continue;
    ++stylized;
    EXPECT_EQ(c["source"], "kaykit");
    EXPECT_DOUBLE_EQ(c["weight"].get<double>(), 0.3);
  }
  EXPECT_EQ(stylized, 2);  // the KayKit walk and its mirror
  EXPECT_EQ(index["summary"]["stylized_clips"], 1);
  EXPECT_EQ(index["summary"]["rest_poses"]["kaykit/Rig_Test"].get<std::string>().rfind("T-pose", 0),
            0u);
  const std::string bad = "'" + test::stmc_binary() + "' data build --mocap '" + mocap +
                          "' --out '" + dir + "/o2' --stylized-weight -1 > '" + dir +
                          "/bad.txt' 2>&1";
  EXPECT_EQ(WEXITSTATUS(std::system(bad.c_str())), 2);
  EXPECT_NE(core::read_file(dir + "/bad.txt").find("--stylized-weight"), std::string::npos);
  const std::string bad_pad = "'" + test::stmc_binary() + "' data build --mocap '" + mocap +
                              "' --out '" + dir + "/o3' --pad-short -2 > '" + dir +
                              "/bad_pad.txt' 2>&1";
  EXPECT_EQ(WEXITSTATUS(std::system(bad_pad.c_str())), 2);
  EXPECT_NE(core::read_file(dir + "/bad_pad.txt").find("--pad-short"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir + "/o3/index.json"));
}
