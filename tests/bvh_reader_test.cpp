// BVH reader: hand-written files (channel orders, End Sites, position channels, CRLF/tabs) with
// hand-computed positions, and errors that name the line.
#include "io/bvh_reader.h"

#include <gtest/gtest.h>

#include <cmath>

#include "stmc/error.h"

using namespace stmc;

namespace {

// Root at (1, 2, 3) rotated by the root channels; child 10 units along +X; End Site 5 along +Y.
std::string two_bone(const std::string& root_channels, const std::string& values,
                     const std::string& nl = "\n") {
  return "HIERARCHY" + nl + "ROOT Hips" + nl + "{" + nl + "\tOFFSET 0 0 0" + nl + "\tCHANNELS 6 " +
         root_channels + nl + "\tJOINT Arm" + nl + "\t{" + nl + "\t\tOFFSET 10 0 0" + nl +
         "\t\tCHANNELS 3 Zrotation Xrotation Yrotation" + nl + "\t\tEnd Site" + nl + "\t\t{" + nl +
         "\t\t\tOFFSET 0 5 0" + nl + "\t\t}" + nl + "\t}" + nl + "}" + nl + "MOTION" + nl +
         "Frames: 1" + nl + "Frame Time: 0.05" + nl + values + nl;
}

motion::Vec3 pos(const io::Bvh& b, const std::vector<double>& w, int frame, int node) {
  const size_t n = b.nodes.size();
  const double* p = &w[(frame * n + node) * 3];
  return {p[0], p[1], p[2]};
}

void expect_vec(const motion::Vec3& a, const motion::Vec3& b) {
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(a[c], b[c], 1e-9) << "component " << c;
}

std::string error_of(const std::string& text) {
  try {
    io::parse_bvh(text, "t.bvh");
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kFormat);
    return e.what();
  }
  ADD_FAILURE() << "no error for:\n" << text;
  return "";
}

}  // namespace

TEST(BvhReader, HierarchyChannelsAndEndSites) {
  const auto b = io::parse_bvh(
      two_bone("Xposition Yposition Zposition Zrotation Xrotation Yrotation", "1 2 3 0 0 0 0 0 0"));
  ASSERT_EQ(b.nodes.size(), 3u);
  EXPECT_EQ(b.nodes[0].name, "Hips");
  EXPECT_EQ(b.nodes[1].name, "Arm");
  EXPECT_EQ(b.nodes[1].parent, 0);
  EXPECT_TRUE(b.nodes[2].end_site);
  EXPECT_EQ(b.nodes[2].name, "Arm_end");
  EXPECT_EQ(b.nodes[2].parent, 1);
  EXPECT_EQ(b.n_channels, 9);
  EXPECT_EQ(b.nodes[1].first_channel, 6);
  EXPECT_EQ(b.nodes[1].line, 6);
  EXPECT_DOUBLE_EQ(b.frame_time, 0.05);
  const auto w = io::bvh_world_positions(b);
  expect_vec(pos(b, w, 0, 0), {1, 2, 3});
  expect_vec(pos(b, w, 0, 1), {11, 2, 3});
  expect_vec(pos(b, w, 0, 2), {11, 7, 3});
  EXPECT_EQ(b.find("Arm"), 1);
  EXPECT_EQ(b.find("nope"), -1);
}

TEST(BvhReader, RotationOrderFollowsTheChannelList) {
  // Root Zrot 90 then Xrot 90 (R = Rz Rx): child +X -> Rz(90) Rx(90) x = Rz(90) x = +Y;
  // End Site offset +Y on the child (no rotation): Rz Rx y = Rz z = z.
  auto b = io::parse_bvh(two_bone("Xposition Yposition Zposition Zrotation Xrotation Yrotation",
                                  "0 0 0 90 90 0 0 0 0"));
  auto w = io::bvh_world_positions(b);
  expect_vec(pos(b, w, 0, 1), {0, 10, 0});
  expect_vec(pos(b, w, 0, 2), {0, 10, 5});
  // The other order (R = Rx Rz): x -> Rx(90) Rz(90) x = Rx y = z; y -> Rx Rz y = Rx(-x) = -x.
  b = io::parse_bvh(two_bone("Xposition Yposition Zposition Xrotation Zrotation Yrotation",
                             "0 0 0 90 90 0 0 0 0"));
  w = io::bvh_world_positions(b);
  expect_vec(pos(b, w, 0, 1), {0, 0, 10});
  expect_vec(pos(b, w, 0, 2), {-5, 0, 10});
  // Position channels listed after rotations, in another order.
  b = io::parse_bvh(
      two_bone("Zrotation Xrotation Yrotation Zposition Yposition Xposition", "0 0 0 3 2 1 0 0 0"));
  w = io::bvh_world_positions(b);
  expect_vec(pos(b, w, 0, 0), {1, 2, 3});
}

TEST(BvhReader, PositionChannelsOnJointsReplaceTheOffset) {
  // Bandai Namco style: 6 channels on every joint; the child's position channels are its local
  // translation (they replace OFFSET, as Blender reads them).
  const std::string text =
      "HIERARCHY\r\nROOT R\r\n{\r\n OFFSET 0 0 0\r\n CHANNELS 6 Xposition Yposition Zposition "
      "Zrotation Xrotation Yrotation\r\n JOINT C\r\n {\r\n  OFFSET 10 0 0\r\n  CHANNELS 6 "
      "Xposition Yposition Zposition Zrotation Xrotation Yrotation\r\n  End Site\r\n  {\r\n   "
      "OFFSET 1 0 0\r\n  }\r\n }\r\n}\r\nMOTION\r\nFrames:\t2\r\nFrame Time:\t0.0333333\r\n"
      "0 0 0 0 0 0 10 0 0 0 0 0\r\n0 0 0 0 0 90 0 20 0 0 0 0\r\n";
  const auto b = io::parse_bvh(text);
  ASSERT_EQ(b.n_frames, 2);
  EXPECT_EQ(b.n_channels, 12);
  const auto w = io::bvh_world_positions(b);
  expect_vec(pos(b, w, 0, 1), {10, 0, 0});
  expect_vec(pos(b, w, 0, 2), {11, 0, 0});
  // Frame 1: root Yrot 90 maps (0, 20, 0) to itself and the End Site's +X to -Z.
  expect_vec(pos(b, w, 1, 1), {0, 20, 0});
  expect_vec(pos(b, w, 1, 2), {0, 20, -1});
  const auto rot = io::bvh_world_rotations(b, 1);
  EXPECT_NEAR(rot[1](0, 2), 1.0, 1e-12);  // Ry(90): x' = z
}

TEST(BvhReader, LayoutVariants) {
  // Braces glued to words, a named End Site, a joint name with a space, zero channels on a
  // joint, "Frames:N" without a space, blank lines after the data.
  const std::string text =
      "HIERARCHY\nROOT Hips{\nOFFSET 0 0 0 CHANNELS 3 Xposition Yposition Zposition\n"
      "JOINT Left Arm {OFFSET 0 1 0 CHANNELS 0\nEnd Site tip { OFFSET 0 0 2 } } }\n"
      "MOTION\nFrames:1\nFrame Time: 0.1\n4 5 6\n\n\n";
  const auto b = io::parse_bvh(text);
  ASSERT_EQ(b.nodes.size(), 3u);
  EXPECT_EQ(b.nodes[1].name, "Left Arm");
  EXPECT_EQ(b.nodes[2].name, "tip");
  const auto w = io::bvh_world_positions(b);
  expect_vec(pos(b, w, 0, 2), {4, 6, 8});
}

TEST(BvhReader, ZeroFrames) {
  const std::string none =
      "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n}\nMOTION\n"
      "Frames: 0\nFrame Time: 0.05\n";
  EXPECT_EQ(io::parse_bvh(none).n_frames, 0);
}

TEST(BvhReader, ErrorsNameTheLine) {
  const std::string ok =
      two_bone("Xposition Yposition Zposition Zrotation Xrotation Yrotation", "1 2 3 0 0 0 0 0 0");
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = ok;
    const size_t p = s.find(from);
    EXPECT_NE(p, std::string::npos) << from;
    return s.replace(p, from.size(), to);
  };
  EXPECT_NE(error_of(replaced("OFFSET 10 0 0", "OFFSET 10 x 0")).find("t.bvh:8:"),
            std::string::npos);
  EXPECT_NE(error_of(replaced("Zrotation Xrotation Yrotation\n\t\tEnd",
                              "Zrotation Xrotation Wrotation\n\t\tEnd"))
                .find("t.bvh:9: BVH: unknown channel 'Wrotation'"),
            std::string::npos);
  EXPECT_NE(error_of(replaced("CHANNELS 3", "CHANNELS 7")).find("t.bvh:9:"), std::string::npos);
  EXPECT_NE(error_of(replaced("Zrotation Xrotation Yrotation\n\t\tEnd",
                              "Zrotation Zrotation Yrotation\n\t\tEnd"))
                .find("listed twice"),
            std::string::npos);
  EXPECT_NE(error_of(replaced("HIERARCHY", "HIERARCH")).find("t.bvh:1:"), std::string::npos);
  EXPECT_NE(error_of(replaced("1 2 3 0 0 0 0 0 0", "1 2 3 0 0 0 0 0")).find("truncated"),
            std::string::npos);
  EXPECT_NE(error_of(replaced("1 2 3 0 0 0 0 0 0", "1 2 3 0 0 0 0 0 0 7")).find("more values"),
            std::string::npos);
  EXPECT_NE(error_of(replaced("1 2 3 0 0 0 0 0 0", "1 2 3 0 0 nan? 0 0 0")).find("t.bvh:19:"),
            std::string::npos);
  EXPECT_NE(error_of(replaced("Frame Time: 0.05", "Frame Time: 0")).find("t.bvh:18:"),
            std::string::npos);
  EXPECT_NE(error_of(replaced("Frames: 1", "Frames: -1")).find("t.bvh:17:"), std::string::npos);
  EXPECT_NE(error_of(replaced("\t\t\tOFFSET 0 5 0", "\t\t\tOFFSET 0 5 0\n\t\t\tCHANNELS 0"))
                .find("End Site"),
            std::string::npos);
  EXPECT_NE(error_of(ok.substr(0, ok.find("MOTION"))).find("MOTION"), std::string::npos);
  EXPECT_NE(error_of(ok.substr(0, ok.find("\t}\n}"))).find("missing '}'"), std::string::npos);
  EXPECT_NE(error_of("").find("t.bvh:1:"), std::string::npos);
  EXPECT_NE(error_of(replaced("JOINT Arm", "JOINT")).find("without a name"), std::string::npos);
}
