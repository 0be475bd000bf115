// The built `stmc plan` binary: the 500 MTT plans at 0.5 s equal the golden ones (seeded ties
// included), a bad file exits with status 2 and a line-naming message.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>

#include "core/file_util.h"
#include "plan_test_util.h"
#include "test_support.h"

namespace stmc {
namespace {

using nlohmann::json;

// Runs `stmc ARGS` in the golden folder; returns the exit status, stdout and stderr.
int run_stmc(const std::string& args, const std::string& dir, std::string* out, std::string* err) {
  const std::string o = dir + "/out.txt";
  const std::string e = dir + "/err.txt";
  const std::string cmd = "cd '" + test::golden_dir() + "' && '" + test::stmc_binary() + "' " +
                          args + " > '" + o + "' 2> '" + e + "'";
  const int status = std::system(cmd.c_str());
  *out = core::read_file(o);
  *err = core::read_file(e);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(CliPlan, MttPlansEqualGolden) {
  const std::string dir = test::temp_dir("cli_plan");
  std::string out, err;
  ASSERT_EQ(run_stmc("plan mtt/MTT.txt --overlap 0.5", dir, &out, &err), 0) << err;
  const json ours = json::parse(out);
  const json gold = test::load_json(test::golden_path("plans_mtt_l10.json")).at("plans");
  ASSERT_EQ(ours.size(), gold.size());
  int n = 0, n_ties = 0;
  for (const auto& g : gold) {
    const json& p = ours.at(g.at("id").get<size_t>());
    EXPECT_EQ(p.at("id"), g.at("id"));
    EXPECT_EQ(p.at("source"), g.at("source"));
    EXPECT_EQ(test::core_plan_json(p), test::core_plan_json(g)) << "MTT " << g.at("id");
    EXPECT_EQ(p.at("tie"), g.at("tie"));
    if (g.at("tie").get<bool>()) {
      ++n_ties;
      EXPECT_EQ(p.at("tie_sites")[0].at("chosen"), g.at("tie_sites")[0].at("chosen_seed1234"));
      EXPECT_EQ(p.at("alternatives").size(), g.at("alternatives").size());
    }
    ++n;
  }
  std::printf("[ cli     ] stmc plan: %d MTT plans equal the golden ones (%d seeded ties)\n", n,
              n_ties);

  // --tie-rule lowest-index gives the sampling cases' choice for MTT 7 (text 1).
  ASSERT_EQ(run_stmc("plan mtt/MTT.txt --tie-rule lowest-index", dir, &out, &err), 0) << err;
  EXPECT_EQ(json::parse(out).at(7).at("tie_sites")[0].at("chosen"), 1);
  // --sinc on an example file.
  ASSERT_EQ(run_stmc("plan timelines/circle.txt --sinc", dir, &out, &err), 0) << err;
  EXPECT_EQ(json::parse(out).at(0).at("n_uncond"), 0);
}

TEST(CliPlan, BadInputExitsWithStatus2) {
  const std::string dir = test::temp_dir("cli_plan_bad");
  core::write_file_atomic(dir + "/bad.txt",
                          std::string("walk # 0 # 5 # legs\nwave # 1 # 3 # Right Arm\n"));
  std::string out, err;
  EXPECT_EQ(run_stmc("plan '" + dir + "/bad.txt'", dir, &out, &err), 2);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(err.rfind("error: ", 0), 0u) << err;
  EXPECT_NE(err.find("bad.txt:2: body part \"Right Arm\" is unknown"), std::string::npos) << err;
  core::write_file_atomic(
      dir + "/gap.json",
      std::string(
          R"({"tracks": [{"intervals": [{"text": "a", "start": 0, "end": 1, "bodyparts": ["legs"]},)"
          R"({"text": "b", "start": 2, "end": 3, "bodyparts": ["legs"]}]}]})"));
  EXPECT_EQ(run_stmc("plan '" + dir + "/gap.json'", dir, &out, &err), 2);
  EXPECT_NE(err.find("no interval covers frames 20 to 40, 1.0 s to 2.0 s"), std::string::npos)
      << err;
  EXPECT_EQ(run_stmc("plan edge/empty_file.txt", dir, &out, &err), 2);
  EXPECT_NE(err.find("no timelines"), std::string::npos) << err;
  EXPECT_EQ(run_stmc("plan timelines/circle.txt --overlap -1", dir, &out, &err), 2);
}

}  // namespace
}  // namespace stmc
