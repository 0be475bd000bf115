// `stmc export`: formats by extension, exit 2 on bad input, and no partial output.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "core/file_util.h"
#include "io/amass_npz.h"
#include "io/bvh_reader.h"
#include "io/motion_json.h"
#include "test_support.h"

using namespace stmc;
namespace fs = std::filesystem;

namespace {

int run(const std::string& args) {
  const std::string cmd = test::stmc_binary() + " " + args + " > /dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

int count_files(const std::string& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.is_regular_file();
  return n;
}

}  // namespace

TEST(ExportCli, DemoToEveryFormatAndBack) {
  const std::string d = test::temp_dir("export_ok");
  ASSERT_EQ(run("export --demo walk --frames 40 -o " + d + "/w.bvh -o " + d + "/w.npz -o " + d +
                "/w.json"),
            0);
  const auto bvh = io::load_bvh(d + "/w.bvh");
  EXPECT_EQ(bvh.n_frames, 40);
  EXPECT_EQ(bvh.find("left_wrist") >= 0, true);
  const Motion from_npz = io::load_amass_npz(d + "/w.npz");
  const Motion from_json = io::load_motion_json(d + "/w.json");
  EXPECT_EQ(from_npz.n_frames, 40);
  EXPECT_EQ(from_json.n_frames, 40);
  for (size_t i = 0; i < from_npz.joints.size(); ++i)
    EXPECT_NEAR(from_json.joints[i], from_npz.joints[i], 1e-6);
  // Converting the JSON back to npz keeps the motion.
  ASSERT_EQ(run("export -q " + d + "/w.json -o " + d + "/w2.npz"), 0);
  const Motion again = io::load_amass_npz(d + "/w2.npz");
  EXPECT_EQ(again.joints, from_json.joints);
  ASSERT_EQ(run("export -q " + d + "/w.npz -o " + d + "/w3.BVH"), 0);
  EXPECT_EQ(io::load_bvh(d + "/w3.BVH").n_frames, 40);
}

TEST(ExportCli, BadInputExits2AndWritesNothing) {
  const std::string d = test::temp_dir("export_bad");
  core::write_file_atomic(d + "/broken.json", std::string("{\"format\": \"stmc-motion\""));
  core::write_file_atomic(d + "/empty.npz", std::string("PK\x05\x06", 4));
  core::write_file_atomic(d + "/motion.txt", std::string("hello"));
  const int before = count_files(d);
  const std::string outs = " -o " + d + "/a.bvh -o " + d + "/a.npz -o " + d + "/a.json";
  EXPECT_EQ(run("export " + d + "/broken.json" + outs), 2);
  EXPECT_EQ(run("export " + d + "/empty.npz" + outs), 2);
  EXPECT_EQ(run("export " + d + "/motion.txt" + outs), 2);
  EXPECT_EQ(run("export " + d + "/missing.json" + outs), 2);
  EXPECT_EQ(run("export --demo dance" + outs), 2);
  EXPECT_EQ(run("export --demo walk -o " + d + "/a.bvh -o " + d + "/a.fbx"), 2);
  EXPECT_EQ(run("export --demo walk -o " + d + "/a.bvh -o " + d + "/no/such/dir/a.npz"), 2);
  EXPECT_EQ(run("export --demo walk -o " + d + "/a.bvh -o " + d + "/a.bvh"), 2);
  EXPECT_EQ(run("export --demo walk"), 2);
  EXPECT_EQ(run("export"), 2);
  EXPECT_EQ(count_files(d), before);  // no output, no temporary file left
}

TEST(ExportCli, AFailedWriteRemovesTheOtherOutputs) {
  const std::string d = test::temp_dir("export_partial");
  fs::create_directories(d + "/taken.json");  // a folder where the second output should go
  EXPECT_EQ(run("export --demo wave -o " + d + "/first.bvh -o " + d + "/taken.json"), 1);
  EXPECT_FALSE(fs::exists(d + "/first.bvh"));
  EXPECT_EQ(count_files(d), 0);
}
