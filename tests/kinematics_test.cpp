#include "motion/kinematics.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "io/safetensors.h"
#include "test_support.h"

using namespace stmc;

// FK of the golden poses/trans with the golden rest joints reproduces the golden joints
// (the golden README's FK convention), for every case in repr_cases.json.
TEST(Kinematics, MatchesGoldenFk) {
  const auto index = nlohmann::json::parse(core::read_file(test::golden_path("repr_cases.json")));
  int n = 0;
  for (const auto& c : index["cases"]) {
    const auto st = io::SafeTensors::load(test::golden_path(c["file"].get<std::string>()));
    const int t = static_cast<int>(st.get("poses").shape[0]);
    const auto joints = motion::forward_kinematics(
        st.get("poses").to_f64(), st.get("trans").to_f64(), st.get("rest_joints").to_f64(), t);
    const auto gold = st.get("joints").to_f64();
    ASSERT_EQ(joints.size(), gold.size());
    double err = 0;
    for (size_t i = 0; i < gold.size(); ++i) err = std::max(err, std::abs(joints[i] - gold[i]));
    EXPECT_LT(err, 1e-9) << c["name"];
    ++n;
  }
  EXPECT_GT(n, 0) << "repr_cases.json lists no cases (repr_c*.safetensors would hold them)";
}
