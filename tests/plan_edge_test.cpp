// Every case of golden plans_edge.json: accepted inputs give the reference's parsed timelines
// and plans; rejected ones fail at a matching stage with an Error(kInvalidInput) whose message
// names the file and line.
#include <gtest/gtest.h>

#include <cstdio>
#include <regex>

#include "plan_test_util.h"
#include "stmc/error.h"
#include "stmc/plan_builder.h"
#include "stmc/timeline.h"
#include "test_support.h"

namespace stmc {
namespace {

using nlohmann::json;

json parsed_json(const std::vector<Timeline>& tls) {
  json out = json::array();
  for (const auto& tl : tls) {
    json t = json::array();
    for (const auto& pt : timeline_frame_texts(tl)) {
      t.push_back({{"text", pt.text},
                   {"start", pt.start},
                   {"end", pt.end},
                   {"bodyparts", body_part_names(pt.bodyparts)}});
    }
    out.push_back(t);
  }
  return out;
}

TEST(PlanEdge, AllCases) {
  const json doc = test::load_json(test::golden_path("plans_edge.json"));
  int n_ok = 0, n_rejected = 0;
  for (const auto& c : doc.at("cases")) {
    const std::string name = c.at("name").get<std::string>();
    const std::string file = c.at("file").get<std::string>();
    const std::string content = c.at("content").get<std::string>();
    ASSERT_EQ(core::read_file(test::golden_path(file)), content)
        << name << ": edge file differs from its case";
    const int l = c.at("overlap_frames").get<int>();
    const PlanOptions opt = PlanOptions::stmc((l + 0.5) / kDefaultFps);
    const std::string stage = c.value("stage", "");
    SCOPED_TRACE(name);

    if (stage == "read_timelines") {
      try {
        (void)parse_timelines(content, file);
        ADD_FAILURE() << name << ": accepted, but the reference rejects it at read_timelines";
      } catch (const Error& e) {
        EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
        EXPECT_TRUE(std::regex_search(
            e.what(), std::regex(std::regex_replace(file, std::regex("\\."), "\\.") + ":[0-9]+: ")))
            << e.what();
      }
      ++n_rejected;
      continue;
    }
    const std::vector<Timeline> tls = parse_timelines(content, file);
    if (c.contains("parsed")) {
      EXPECT_EQ(parsed_json(tls), c.at("parsed"));
    }
    PythonTieBreaker ties(1234);
    if (!c.at("ok").get<bool>()) {
      try {
        (void)build_plans(tls, opt, ties);
        ADD_FAILURE() << name << ": planned, but the reference fails at " << stage;
      } catch (const Error& e) {
        EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
        if (!tls.empty()) {  // an empty file has no line to name
          EXPECT_TRUE(std::regex_search(e.what(), std::regex(":[0-9]+: |\\(line [0-9]+\\)")))
              << e.what();
        }
        std::printf("[ edge    ] %-28s -> %s\n", name.c_str(), e.what());
      }
      ++n_rejected;
      continue;
    }
    const std::vector<Plan> plans = build_plans(tls, opt, ties);
    const json& gold = c.at("plans");
    ASSERT_EQ(plans.size(), gold.size());
    for (size_t i = 0; i < plans.size(); ++i) {
      EXPECT_EQ(test::core_plan_json(plans[i]), test::core_plan_json(gold[i]));
      EXPECT_EQ(plans[i].tie, gold[i].at("tie").get<bool>());
      if (plans[i].tie) {
        ASSERT_EQ(plans[i].tie_sites.size(), gold[i].at("tie_sites").size());
        for (size_t s = 0; s < plans[i].tie_sites.size(); ++s) {
          EXPECT_EQ(plans[i].tie_sites[s].chosen,
                    gold[i].at("tie_sites")[s].at("chosen_seed1234").get<int>());
        }
        ASSERT_EQ(plans[i].alternatives.size(), gold[i].at("alternatives").size());
        for (size_t a = 0; a < plans[i].alternatives.size(); ++a) {
          EXPECT_EQ(test::core_plan_json(plans[i].alternatives[a].plan),
                    test::core_plan_json(gold[i].at("alternatives")[a].at("plan")));
        }
      }
      EXPECT_TRUE(test::net_weight_one(plans[i]));
    }
    ++n_ok;
  }
  EXPECT_GT(n_ok + n_rejected, 0);
  std::printf(
      "[ golden  ] %d edge cases: %d accepted with equal plans, %d rejected with a reason\n",
      n_ok + n_rejected, n_ok, n_rejected);
}

}  // namespace
}  // namespace stmc
