// Motion JSON: round trip (to the documented 1e-6 rounding) and field-naming errors.
#include "io/motion_json.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "motion/rotation.h"
#include "motion/synthetic_motion.h"
#include "stmc/error.h"

using namespace stmc;

TEST(MotionJson, RoundTrip) {
  const Motion m = motion::make_synthetic_motion("walk", 25);
  const std::string text = io::write_motion_json(m);
  const auto j = nlohmann::json::parse(text);
  EXPECT_EQ(j["format"], "stmc-motion");
  EXPECT_EQ(j["joint_names"][15], "head");
  EXPECT_EQ(j["parents"][23], 21);
  EXPECT_EQ(j["rotations"][0].size(), 22u);
  EXPECT_EQ(j["rotations"][0][0].size(), 4u);
  EXPECT_GE(j["rotations"][3][5][0].get<double>(), 0.0);  // w >= 0
  const Motion back = io::parse_motion_json(text, "m.json");
  ASSERT_EQ(back.n_frames, m.n_frames);
  EXPECT_EQ(back.fps, m.fps);
  for (size_t i = 0; i < m.joints.size(); ++i) EXPECT_NEAR(back.joints[i], m.joints[i], 5.1e-7);
  for (size_t i = 0; i < m.trans.size(); ++i) EXPECT_NEAR(back.trans[i], m.trans[i], 5.1e-7);
  // Rotations: compare as matrices (axis-angle near pi is not unique).
  double err = 0;
  for (size_t i = 0; i < m.poses.size(); i += 3) {
    const auto a = motion::axis_angle_to_matrix({m.poses[i], m.poses[i + 1], m.poses[i + 2]});
    const auto b =
        motion::axis_angle_to_matrix({back.poses[i], back.poses[i + 1], back.poses[i + 2]});
    for (int k = 0; k < 9; ++k) err = std::max(err, std::abs(a.m[k] - b.m[k]));
  }
  EXPECT_LT(err, 1e-5);
}

TEST(MotionJson, ErrorsNameTheField) {
  const Motion m = motion::make_synthetic_motion("wave", 3);
  const auto good = nlohmann::json::parse(io::write_motion_json(m));
  auto message = [](const nlohmann::json& j) {
    try {
      io::parse_motion_json(j.dump(), "in.json");
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kFormat);
      return std::string(e.what());
    }
    ADD_FAILURE() << "accepted";
    return std::string();
  };
  auto j = good;
  j.erase("fps");
  EXPECT_NE(message(j).find("in.json: fps: missing"), std::string::npos);
  j = good;
  j["joints"][1][3] = {1, 2};
  EXPECT_NE(message(j).find("joints[1][3]: expected 3 numbers"), std::string::npos);
  j = good;
  j["n_frames"] = 4;
  EXPECT_NE(message(j).find("trans: expected an array of n_frames = 4"), std::string::npos);
  j = good;
  j["rotations"][2][7] = {0, 0, 0, 0};
  EXPECT_NE(message(j).find("rotations[2][7]: zero quaternion"), std::string::npos);
  j = good;
  j["up_axis"] = "y";
  EXPECT_NE(message(j).find("up_axis"), std::string::npos);
  j = good;
  j["format"] = "other";
  EXPECT_NE(message(j).find("format"), std::string::npos);
  j = good;
  j["joint_names"][3] = "chest";
  EXPECT_NE(message(j).find("joint_names[3]"), std::string::npos);
  EXPECT_THROW(io::parse_motion_json("{not json", "x.json"), Error);
  EXPECT_THROW(io::parse_motion_json("[]", "x.json"), Error);
}
