// Every plan of every golden plans_*.json file (discovered by globbing) equals ours: the file
// named in `source` is read and planned like the reference (Python random seeded 1234 once per
// file and mode, the stream continuing over the file's timelines in order).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <tuple>

#include "plan_test_util.h"
#include "stmc/plan_builder.h"
#include "stmc/timeline.h"
#include "test_support.h"

namespace stmc {
namespace {

using nlohmann::json;

std::vector<std::string> golden_plan_files() {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(test::golden_dir())) {
    const std::string name = e.path().filename().string();
    if (name.rfind("plans_", 0) == 0 && e.path().extension() == ".json")
      out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// l frames -> seconds that give back l through int(20 * s).
double overlap_seconds_for(int l) {
  return (l + 0.5) / kDefaultFps;
}

void check_tie(const Plan& ours, const json& gold, const std::string& what, int* n_ties) {
  ASSERT_TRUE(ours.tie) << what;
  ++*n_ties;
  const json& sites = gold.at("tie_sites");
  ASSERT_EQ(ours.tie_sites.size(), sites.size()) << what;
  for (size_t s = 0; s < sites.size(); ++s) {
    const TieSite& t = ours.tie_sites[s];
    EXPECT_EQ(json::array({t.subinterval.start, t.subinterval.end}), sites[s].at("subinterval"))
        << what;
    EXPECT_EQ(t.subinterval_index, sites[s].at("subinterval_index").get<int>()) << what;
    EXPECT_EQ(t.legs_branch ? "legs" : "no-legs", sites[s].at("branch").get<std::string>()) << what;
    EXPECT_EQ(json(t.candidates), sites[s].at("candidates")) << what;
    const char* key = sites[s].contains("chosen_seed1234") ? "chosen_seed1234" : "chosen";
    EXPECT_EQ(t.chosen, sites[s].at(key).get<int>()) << what << ": seeded tie choice";
  }
  // Our plan is one of the golden outcomes, and our alternatives are exactly the golden ones.
  const json mine = test::core_plan_json(ours);
  bool found = false;
  for (const auto& alt : gold.at("alternatives"))
    found = found || test::core_plan_json(alt.at("plan")) == mine;
  EXPECT_TRUE(found) << what << ": plan is none of the golden alternatives";
  ASSERT_EQ(ours.alternatives.size(), gold.at("alternatives").size()) << what;
  for (size_t a = 0; a < ours.alternatives.size(); ++a) {
    const json& g = gold.at("alternatives")[a];
    EXPECT_EQ(json(ours.alternatives[a].bases), g.at("bases")) << what;
    EXPECT_EQ(test::core_plan_json(ours.alternatives[a].plan), test::core_plan_json(g.at("plan")))
        << what;
  }
}

TEST(PlanGolden, AllPlanFiles) {
  int n_files = 0, n_plans = 0, n_ties = 0, n_invariant = 0;
  for (const std::string& path : golden_plan_files()) {
    const json doc = test::load_json(path);
    if (!doc.contains("plans")) continue;  // plans_edge.json has "cases": see plan_edge_test
    ++n_files;
    // Group by (source, mode): each group is one reference run over the file.
    std::map<std::tuple<std::string, int, bool, bool>, std::vector<const json*>> groups;
    for (const auto& p : doc.at("plans")) {
      groups[{p.at("source").get<std::string>(), p.at("overlap_frames").get<int>(),
              p.at("extend").get<bool>(), p.at("uncond").get<bool>()}]
          .push_back(&p);
    }
    for (const auto& [key, plans] : groups) {
      const auto& [source, l, extend, uncond] = key;
      const std::vector<Timeline> tls =
          read_timelines_file(test::golden_source_path(test::golden_dir(), source));
      PlanOptions opt{overlap_seconds_for(l), extend, uncond};
      PythonTieBreaker ties(1234);
      size_t last = 0;
      for (const json* g : plans)
        last = std::max(last, g->at("id").is_number() ? g->at("id").get<size_t>() : 0);
      ASSERT_LT(last, tls.size()) << source;
      std::vector<Plan> ours;
      for (size_t i = 0; i <= last; ++i) ours.push_back(build_plan(tls[i], opt, ties));
      for (const json* g : plans) {
        const size_t id = g->at("id").is_number() ? g->at("id").get<size_t>() : 0;
        const std::string what =
            path + ": " + source + " #" + std::to_string(id) + " l=" + std::to_string(l);
        const Plan& p = ours[id];
        EXPECT_EQ(test::core_plan_json(p), test::core_plan_json(*g)) << what;
        EXPECT_EQ(p.tie, g->at("tie").get<bool>()) << what;
        if (g->at("tie").get<bool>()) check_tie(p, *g, what, &n_ties);
        if (uncond) {
          EXPECT_TRUE(test::net_weight_one(p)) << what;
          ++n_invariant;
        }
        // JSON round trip of our plan, and the golden object read back gives the same JSON.
        const Plan back = timeline::plan_from_json(json::parse(timeline::plan_to_json(p).dump()));
        EXPECT_EQ(test::core_plan_json(back), test::core_plan_json(p)) << what;
        EXPECT_EQ(test::core_plan_json(timeline::plan_from_json(*g)), test::core_plan_json(*g))
            << what;
        ++n_plans;
      }
    }
  }
  EXPECT_GT(n_plans, 0) << "no plans_*.json with \"plans\" in " << test::golden_dir();
  std::printf(
      "[ golden  ] %d plans from %d plans_*.json files equal (%d tie plans: seeded choice and "
      "alternatives; net weight 1 on %d STMC plans)\n",
      n_plans, n_files, n_ties, n_invariant);
}

// The same through the invariant on the golden plans themselves (read with plan_from_json).
TEST(PlanGolden, GoldenPlansHaveNetWeightOne) {
  int n = 0;
  for (const std::string& path : golden_plan_files()) {
    const json doc = test::load_json(path);
    if (!doc.contains("plans")) continue;
    for (const auto& g : doc.at("plans")) {
      const Plan p = timeline::plan_from_json(g);
      if (!p.uncond) continue;
      EXPECT_TRUE(test::net_weight_one(p)) << path << " #" << g.at("id").dump();
      for (const auto& alt : p.alternatives) EXPECT_TRUE(test::net_weight_one(alt.plan)) << path;
      ++n;
    }
  }
  std::printf("[ golden  ] net weight 1 holds on %d golden STMC plans\n", n);
}

// The sampling cases' plans use the lowest-index tie rule (sampling_cases.json "tie_rule").
TEST(PlanGolden, SamplingCasePlansLowestIndex) {
  const json doc = test::load_json(test::golden_path("sampling_cases.json"));
  int n = 0;
  for (const auto& c : doc.at("cases")) {
    for (const auto& g : c.at("plans")) {
      std::string source = g.at("source").get<std::string>();
      size_t index = 0;
      if (const size_t hash = source.find('#'); hash != std::string::npos) {
        index = std::stoul(source.substr(hash + 1));
        source = source.substr(0, hash);
      }
      const std::vector<Timeline> tls =
          read_timelines_file(test::golden_source_path(test::golden_dir(), source));
      ASSERT_LT(index, tls.size());
      const int l = g.at("overlap_frames").get<int>();
      LowestIndexTieBreaker ties;
      const Plan p = build_plan(tls[index],
                                PlanOptions{overlap_seconds_for(l), g.at("extend").get<bool>(),
                                            g.at("uncond").get<bool>()},
                                ties);
      const std::string what =
          c.at("name").get<std::string>() + ": " + g.at("source").get<std::string>();
      EXPECT_EQ(test::core_plan_json(p), test::core_plan_json(g)) << what;
      if (g.contains("tie_sites")) {
        ASSERT_EQ(p.tie_sites.size(), g.at("tie_sites").size()) << what;
        for (size_t s = 0; s < p.tie_sites.size(); ++s) {
          EXPECT_EQ(p.tie_sites[s].chosen, g.at("tie_sites")[s].at("chosen").get<int>()) << what;
        }
      }
      ++n;
    }
  }
  std::printf("[ golden  ] %d sampling-case plans equal with the lowest-index tie rule\n", n);
}

}  // namespace
}  // namespace stmc
