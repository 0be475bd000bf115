// Issue 20 through the programs: `stmc generate` cleans up by default (one skeleton: no
// joint-mismatch warning for the BVH/glTF), --no-cleanup returns the motion as decoded, and
// --report writes the diagnostics; the engine's option does the same for library users.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "core/file_util.h"
#include "motion/pose_fit.h"
#include "stmc/engine.h"
#include "stmc/motion_files.h"
#include "test_support.h"
#include "tiny_model.h"

namespace {

using namespace stmc;

const std::string& model_path() {
  static const std::string p = test::make_tiny_model({"", "walk forward", "wave"}, "cleanup_cli");
  return p;
}

std::string run_out(const std::string& args, int* rc) {
  const std::string dir = test::temp_dir("cleanup_cli_run");
  const int r =
      std::system((test::stmc_binary() + " " + args + " > " + dir + "/out.txt 2>&1").c_str());
  *rc = WIFEXITED(r) ? WEXITSTATUS(r) : -1;
  return core::read_file(dir + "/out.txt");
}

TEST(CleanupEngine, OnByDefaultOffOnRequest) {
  Engine engine = Engine::load(model_path());
  Timeline tl =
      parse_timelines("walk forward # 0 # 3 # legs\nwave # 1 # 2 # right arm\n", "t").front();
  GenerateOptions o;
  o.sampler = SamplerKind::kDdim;
  o.steps = 3;
  GenerateStats stats;
  const Motion clean = engine.generate(tl, o, &stats);
  ASSERT_EQ(stats.cleanup.size(), 1u);
  EXPECT_TRUE(stats.cleanup[0].one_skeleton);
  o.cleanup = false;
  GenerateStats raw_stats;
  const Motion raw = engine.generate(tl, o, &raw_stats);
  EXPECT_TRUE(raw_stats.cleanup.empty());
  // A random model's decoded joints are far from any rigid skeleton; the cleaned ones are one.
  EXPECT_GT(motion::fit_skeleton(raw).max_joint_error_m, 0.02);
  EXPECT_LT(motion::fit_skeleton(clean).max_joint_error_m, 1e-6);
  EXPECT_GT(stats.cleanup[0].bone_length_variation_cm, 1.0);
}

TEST(CleanupCli, GenerateWarnsOnlyWithoutCleanupAndWritesTheReport) {
  STMC_SKIP_WITHOUT_STMC_BINARY();
  const std::string dir = test::temp_dir("cleanup_cli_gen");
  std::ofstream(dir + "/t.txt") << "walk forward # 0 # 3 # legs\nwave # 1 # 2 # right arm\n";
  const std::string common =
      "generate " + dir + "/t.txt --model " + model_path() + " --sampler ddim --steps 3 -q";
  int rc = 0;
  std::string out =
      run_out(common + " --no-cleanup -o " + dir + "/raw.bvh -o " + dir + "/raw.glb", &rc);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("joints differ from the motion's"), std::string::npos) << out;
  EXPECT_NE(out.find("diagnostics:"), std::string::npos) << out;
  EXPECT_NE(out.find("no clean-up"), std::string::npos) << out;

  out = run_out(common + " -o " + dir + "/a.bvh -o " + dir + "/a.glb -o " + dir +
                    "/a.json --report " + dir + "/r.json",
                &rc);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_EQ(out.find("joints differ"), std::string::npos) << out;
  const auto r = nlohmann::json::parse(core::read_file(dir + "/r.json"));
  const auto& d = r.at("diagnostics");
  for (const char* k : {"foot_skating_cm_s", "floor_penetration_cm", "floating_cm",
                        "bone_length_variation_cm", "seams", "prompts", "cleanup"})
    EXPECT_TRUE(d.contains(k)) << k;
  EXPECT_EQ(d["seams"].size(), 2u);  // boundaries at 1 s and 2 s
  EXPECT_EQ(d["seams"][0]["frame"], 20);
  EXPECT_EQ(d["prompts"][1]["text"], "wave");
  EXPECT_GT(d["bone_length_variation_cm"].get<double>(), 1.0);
  EXPECT_TRUE(d["cleanup"]["one_skeleton"].get<bool>());
  EXPECT_EQ(r["summary"].get<std::string>().find("skating"), 0u) << r["summary"];
  // The report's motion is the one written.
  EXPECT_EQ(load_motion_file(dir + "/a.json").n_frames, r["frames"].get<int>());

  // Bad report paths: exit 2, nothing written.
  out = run_out(common + " -o " + dir + "/b.json --report " + dir + "/r.txt", &rc);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("--report"), std::string::npos) << out;
  out = run_out(common + " -o " + dir + "/c.json --report " + dir + "/c.json", &rc);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_FALSE(std::filesystem::exists(dir + "/b.json"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/c.json"));
}

}  // namespace
