// `stmc render TIMELINE` end to end with the tiny random model: the timeline is generated (one
// or two modes side by side) and drawn; the motion has the timeline's length; bad options exit
// 2 before generation and write nothing.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>

#include "core/file_util.h"
#include "test_support.h"
#include "tiny_model.h"

using namespace stmc;
namespace fs = std::filesystem;

TEST(RenderCommand, GeneratesAndDrawsATimeline) {
  const std::string dir = test::temp_dir("render_timeline");
  // 3 s at 20 fps: 60 frames, 0 to 59.
  core::write_file_atomic(dir + "/t.txt",
                          "walk in a circle # 0.0 # 3.0 # legs\n"
                          "wave the right hand # 1.0 # 2.0 # right arm\n");
  const std::string model = test::make_tiny_model(
      {"", "walk in a circle", "wave the right hand", "walk in a circle while wave the right hand",
       "walk in a circle and then wave the right hand"},
      "render_model");
  const std::string base =
      "render " + dir + "/t.txt --model " + model + " --size 160x120 --seed 1 -q -o " + dir;
  EXPECT_EQ(test::run_stmc(base + "/last.png --frame 59"), 0);
  EXPECT_TRUE(fs::exists(dir + "/last.png"));
  EXPECT_EQ(test::run_stmc(base + "/side.gif --compare sinc"), 0);
  EXPECT_GT(fs::file_size(dir + "/side.gif"), 1000u);
  // The generated motion ends at frame 59; an unknown mode to compare with is refused before
  // generation.
  EXPECT_EQ(test::run_stmc(base + "/late.png --frame 60"), 2);
  EXPECT_EQ(test::run_stmc(base + "/bad.gif --compare tango"), 2);
  EXPECT_FALSE(fs::exists(dir + "/late.png"));
  EXPECT_FALSE(fs::exists(dir + "/bad.gif"));
}
