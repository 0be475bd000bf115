// One Text and Single-track baselines derived from MTT.txt equal the reference's files
// (mtt/create_baselines.py output in golden/mtt/baselines/), line for line.
#include <gtest/gtest.h>

#include <cstdio>

#include "core/file_util.h"
#include "stmc/timeline.h"
#include "test_support.h"

namespace stmc {
namespace {

// The file's blocks (one timeline each), as written, without the separating blank line.
std::vector<std::string> blocks(const std::string& bytes) {
  std::vector<std::string> out;
  size_t pos = 0;
  while (pos < bytes.size()) {
    size_t end = bytes.find("\n\n", pos);
    if (end == std::string::npos) end = bytes.size();
    out.push_back(bytes.substr(pos, end + 1 - pos));
    pos = end + 2;
  }
  return out;
}

TEST(TimelineBaselines, MttOnetextAndSingletrack) {
  const auto mtt = read_timelines_file(test::golden_path("mtt/MTT.txt"));
  const auto one = blocks(core::read_file(test::golden_path("mtt/baselines/MTT_onetext.txt")));
  const auto single =
      blocks(core::read_file(test::golden_path("mtt/baselines/MTT_singletrack.txt")));
  ASSERT_EQ(one.size(), mtt.size());
  ASSERT_EQ(single.size(), mtt.size());
  int n = 0;
  for (size_t i = 0; i < mtt.size(); ++i) {
    const Timeline o = make_onetext(mtt[i]);
    const Timeline s = make_singletrack(mtt[i]);
    ASSERT_EQ(o.intervals.size(), 1u);
    for (const auto& it : s.intervals) EXPECT_EQ(it.track, 0);
    EXPECT_EQ(write_timelines_text({o}), one[i] + "\n") << "onetext " << i;
    EXPECT_EQ(write_timelines_text({s}), single[i] + "\n") << "singletrack " << i;
    n += 2;
  }
  std::printf(
      "[ golden  ] %d baseline timelines (onetext + singletrack of %zu MTT timelines) equal\n", n,
      mtt.size());
}

TEST(TimelineBaselines, GeneralTimelines) {
  // Two sequential texts on track 0 and two overlays: "and then" joins track 0, "while" the rest.
  const auto tls = parse_timelines(
      "walk # 1 # 4 # legs\nwave # 2 # 3 # right arm\nrun # 4 # 12 # legs\nnod # 5 # 6 # head\n",
      "g.txt");
  const Timeline o = make_onetext(tls[0]);
  EXPECT_EQ(o.intervals[0].text, "walk and then run while wave while nod");
  EXPECT_EQ(o.intervals[0].start, 0.0);
  EXPECT_EQ(o.intervals[0].end, 9.8);  // span 11 s capped at 9.8 s
  const Timeline s = make_singletrack(tls[0]);
  ASSERT_EQ(s.intervals.size(), 6u);
  EXPECT_EQ(s.intervals[1].text, "walk while wave");
  EXPECT_EQ(s.intervals[4].text, "run while nod");
  EXPECT_EQ(s.intervals[4].bodyparts,
            body_part_bit(BodyPart::kLegs) | body_part_bit(BodyPart::kHead));
}

}  // namespace
}  // namespace stmc
