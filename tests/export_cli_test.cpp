// Motion files by extension (stmc/motion_files.h) and `stmc export`: formats, bad input rejected
// before anything is written, no partial output. The library is tested in-process; a few runs
// of the binary check the exit statuses (each start loads the whole program).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>

#include "core/file_util.h"
#include "io/amass_npz.h"
#include "io/bvh_reader.h"
#include "io/motion_json.h"
#include "motion/synthetic_motion.h"
#include "stmc/error.h"
#include "stmc/motion_files.h"
#include "test_support.h"

using namespace stmc;
namespace fs = std::filesystem;

namespace {

int count_files(const std::string& dir) {
  int n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) n += e.is_regular_file();
  return n;
}

}  // namespace

TEST(MotionFiles, EveryFormatAndBack) {
  const std::string d = test::temp_dir("motion_files_ok");
  const Motion m = motion::make_synthetic_motion("walk", 40);
  const auto result = save_motion_files(m, {d + "/w.bvh", d + "/w.npz", d + "/w.JSON"});
  EXPECT_TRUE(result.warnings.empty());
  EXPECT_EQ(io::load_bvh(d + "/w.bvh").n_frames, 40);
  const Motion from_npz = load_motion_file(d + "/w.npz");
  const Motion from_json = load_motion_file(d + "/w.JSON");
  EXPECT_EQ(from_npz.joints, m.joints);
  ASSERT_EQ(from_json.joints.size(), m.joints.size());
  for (size_t i = 0; i < m.joints.size(); ++i) EXPECT_NEAR(from_json.joints[i], m.joints[i], 1e-6);
  EXPECT_EQ(count_files(d), 3);
}

TEST(MotionFiles, BadInputIsRejectedBeforeWriting) {
  const std::string d = test::temp_dir("motion_files_bad");
  core::write_file_atomic(d + "/broken.json", std::string("{\"format\": \"stmc-motion\""));
  core::write_file_atomic(d + "/empty.npz", std::string("PK\x05\x06", 4));
  core::write_file_atomic(d + "/motion.txt", std::string("hello"));
  const int before = count_files(d);
  EXPECT_EQ(test::error_code_of([&] { load_motion_file(d + "/broken.json"); }), ErrorCode::kFormat);
  EXPECT_EQ(test::error_code_of([&] { load_motion_file(d + "/empty.npz"); }), ErrorCode::kFormat);
  EXPECT_EQ(test::error_code_of([&] { load_motion_file(d + "/motion.txt"); }),
            ErrorCode::kInvalidInput);
  EXPECT_EQ(test::error_code_of([&] { load_motion_file(d + "/missing.json"); }),
            ErrorCode::kInvalidInput);
  const Motion m = motion::make_synthetic_motion("wave", 5);
  for (const std::vector<std::string>& outs : std::vector<std::vector<std::string>>{
           {},
           {d + "/a.bvh", d + "/a.fbx"},
           {d + "/a.bvh", d + "/no/such/dir/a.npz"},
           {d + "/a.bvh", d + "/./a.bvh"},
       })
    EXPECT_EQ(test::error_code_of([&] { save_motion_files(m, outs); }), ErrorCode::kInvalidInput);
  Motion bad = m;
  bad.joints.pop_back();
  EXPECT_EQ(test::error_code_of([&] { save_motion_files(bad, {d + "/a.bvh"}); }),
            ErrorCode::kInvalidInput);
  EXPECT_EQ(count_files(d), before);  // no output, no temporary file left
}

TEST(MotionFiles, AFailedWriteRemovesTheOtherOutputs) {
  const std::string d = test::temp_dir("motion_files_partial");
  fs::create_directories(d + "/taken.json");  // a folder where the second output should go
  const Motion m = motion::make_synthetic_motion("wave", 5);
  EXPECT_EQ(test::error_code_of([&] {
              save_motion_files(m, {d + "/first.bvh", d + "/taken.json"});
            }),
            ErrorCode::kIo);
  EXPECT_FALSE(fs::exists(d + "/first.bvh"));
  EXPECT_EQ(count_files(d), 0);
}

TEST(ExportCli, ExitStatuses) {
  STMC_SKIP_WITHOUT_STMC_BINARY();
  const std::string d = test::temp_dir("export_cli");
  ASSERT_EQ(test::run_stmc("export --demo walk --frames 30 -o " + d + "/w.bvh -o " + d + "/w.json"),
            0);
  ASSERT_EQ(test::run_stmc("export -q " + d + "/w.json -o " + d + "/w.npz"), 0);
  EXPECT_EQ(io::load_amass_npz(d + "/w.npz").n_frames, 30);
  const int before = count_files(d);
  core::write_file_atomic(d + "/broken.json", std::string("[1, 2"));
  EXPECT_EQ(test::run_stmc("export " + d + "/broken.json -o " + d + "/a.bvh -o " + d + "/a.npz"),
            2);
  EXPECT_EQ(test::run_stmc("export --demo dance -o " + d + "/a.bvh"), 2);
  EXPECT_EQ(test::run_stmc("export --demo walk"), 2);  // no output
  EXPECT_EQ(count_files(d), before + 1);               // only broken.json was added
  fs::create_directories(d + "/taken.json");
  EXPECT_EQ(test::run_stmc("export --demo walk -o " + d + "/first.bvh -o " + d + "/taken.json"), 1);
  EXPECT_FALSE(fs::exists(d + "/first.bvh"));
}
