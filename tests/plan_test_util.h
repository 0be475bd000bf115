// Helpers shared by the plan tests: golden JSON access and the plan invariants.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/file_util.h"
#include "stmc/plan.h"
#include "timeline/plan_json.h"

namespace stmc::test {

// A plan's `source` as a golden path: the reference's assets/circle.txt is copied as
// timelines/circle.txt (golden README §2), so a missing file is looked up in timelines/.
inline std::string golden_source_path(const std::string& golden_dir, const std::string& source) {
  namespace fs = std::filesystem;
  const fs::path direct = fs::path(golden_dir) / source;
  if (fs::exists(direct)) return direct.string();
  return (fs::path(golden_dir) / "timelines" / fs::path(source).filename()).string();
}

inline nlohmann::json load_json(const std::string& path) {
  return nlohmann::json::parse(core::read_file(path));
}

// A plan's JSON without the keys that are not part of the plan proper (identity, tie data,
// golden-only extras), for exact comparison.
inline nlohmann::json core_plan_json(const nlohmann::json& j) {
  nlohmann::json c = j;
  for (const char* k : {"id", "source", "tie", "tie_sites", "alternatives", "weights_all_one"})
    c.erase(k);
  return c;
}

inline nlohmann::json core_plan_json(const Plan& p) {
  return core_plan_json(nlohmann::json::parse(timeline::plan_to_json(p).dump()));
}

// STMC: for every body part and frame t < max_t, (#bp_info outs covering t) -
// (#bp_trans_info outs covering t) == 1 (golden README §2). SINC: exactly one bp_info out.
inline ::testing::AssertionResult net_weight_one(const Plan& p) {
  for (int bp = 0; bp < kNumBodyParts; ++bp) {
    std::vector<int> w(static_cast<size_t>(p.max_t), 0);
    for (const auto& c : p.bp_info[bp]) {
      for (int t = c.out.start; t < c.out.end; ++t) ++w[static_cast<size_t>(t)];
    }
    for (const auto& c : p.bp_trans_info[bp]) {
      for (int t = c.out.start; t < c.out.end; ++t) --w[static_cast<size_t>(t)];
    }
    for (int t = 0; t < p.max_t; ++t) {
      if (w[static_cast<size_t>(t)] != 1) {
        return ::testing::AssertionFailure() << "body part " << kBodyPartNames[bp] << " frame " << t
                                             << " has net weight " << w[static_cast<size_t>(t)];
      }
    }
  }
  return ::testing::AssertionSuccess();
}

}  // namespace stmc::test
