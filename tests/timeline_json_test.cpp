// The JSON timeline format: both formats give the same model, round trips, error paths.
#include <gtest/gtest.h>

#include "core/file_util.h"
#include "stmc/error.h"
#include "stmc/plan_builder.h"
#include "stmc/timeline.h"
#include "test_support.h"
#include "timeline/plan_json.h"

namespace stmc {
namespace {

std::string json_error(const std::string& content) {
  try {
    (void)parse_timelines(content, "t.json", TimelineFormat::kJson);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    return e.what();
  }
  ADD_FAILURE() << "accepted: " << content;
  return "";
}

void expect_same_intervals(const Timeline& a, const Timeline& b, const std::string& what) {
  ASSERT_EQ(a.intervals.size(), b.intervals.size()) << what;
  for (size_t i = 0; i < a.intervals.size(); ++i) {
    EXPECT_EQ(a.intervals[i].text, b.intervals[i].text) << what;
    EXPECT_EQ(a.intervals[i].start, b.intervals[i].start) << what;
    EXPECT_EQ(a.intervals[i].end, b.intervals[i].end) << what;
    EXPECT_EQ(a.intervals[i].bodyparts, b.intervals[i].bodyparts) << what;
    EXPECT_EQ(a.intervals[i].track, b.intervals[i].track) << what;
  }
}

TEST(TimelineJson, SameModelAsText) {
  const std::string json = R"({"fps": 20, "overlap": 1.0, "name": "circle",
    "tracks": [{"name": "body", "intervals": [{"text": "walking in a circle", "start": 0.0, "end": 8.0, "bodyparts": ["legs"]}]},
               {"intervals": [{"text": "raising both arms in the air", "start": 2.0, "end": 5.0, "bodyparts": ["right arm", "left hand"]}]}]})";
  const auto from_json = parse_timelines(json, "c.json");
  const auto from_text =
      read_timelines_file(test::golden_path("timelines/walking_circle_raising_arms.txt"));
  ASSERT_EQ(from_json.size(), 1u);
  expect_same_intervals(from_json[0], from_text[0], "json vs text");
  EXPECT_EQ(from_json[0].overlap, 1.0);
  EXPECT_EQ(from_json[0].name, "circle");
  EXPECT_EQ(from_json[0].track_names, std::vector<std::string>{"body"});
  EXPECT_EQ(from_json[0].intervals[1].location, "c.json: tracks[1].intervals[0]");
  LowestIndexTieBreaker t1, t2;
  EXPECT_EQ(timeline::plan_to_json(build_plan(from_json[0], PlanOptions{}, t1)),
            timeline::plan_to_json(build_plan(from_text[0], PlanOptions{}, t2)));
}

TEST(TimelineJson, RoundTripMttAndOrder) {
  auto tls = read_timelines_file(test::golden_path("mtt/MTT.txt"));
  // Put text 2 on track 0 to force a file order that is not track-major ("index" is written).
  tls[3].intervals[2].track = 0;
  tls[3].intervals[0].track = 1;
  const std::string json = write_timelines_json(tls);
  const auto back = parse_timelines(json, "m.json");
  ASSERT_EQ(back.size(), tls.size());
  for (size_t i = 0; i < tls.size(); ++i)
    expect_same_intervals(back[i], tls[i], "timeline " + std::to_string(i));
  EXPECT_NE(json.find("\"index\""), std::string::npos);
  // Single timeline -> an object; a top-level array is also accepted.
  const std::string one = write_timelines_json({tls[0]});
  EXPECT_EQ(one.find("\"timelines\""), std::string::npos);
  EXPECT_EQ(parse_timelines("[" + one + "," + one + "]", "a.json").size(), 2u);
  // The file writer picks the format by extension, atomically.
  const std::string dir = test::temp_dir("timeline_json");
  write_timelines_file(dir + "/x.json", {tls[0]});
  write_timelines_file(dir + "/x.txt", {tls[0]});
  expect_same_intervals(read_timelines_file(dir + "/x.json")[0], tls[0], "x.json");
  expect_same_intervals(read_timelines_file(dir + "/x.txt")[0], tls[0], "x.txt");
}

// The web editor's strip lock ("locked": true, docs/web.md) is read and has no effect.
TEST(TimelineJson, EditorLocksAreAcceptedAndIgnored) {
  const std::string plain = R"({"tracks": [{"intervals": [
      {"text": "walk", "start": 0, "end": 5, "bodyparts": ["legs"]}]}]})";
  std::string locked = plain;
  locked.replace(locked.find("\"bodyparts\""), 0, "\"locked\": true, ");
  const auto a = parse_timelines(plain, "a.json"), b = parse_timelines(locked, "b.json");
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  expect_same_intervals(b[0], a[0], "locked");
}

TEST(TimelineJson, ErrorsNameThePath) {
  const std::string head =
      R"({"tracks": [{"intervals": [{"text": "walk", "start": 0, "end": 5, "bodyparts": ["legs"]}]}, {"intervals": [)";
  struct Case {
    std::string body;
    std::string want;
  };
  const Case cases[] = {
      {R"({"text": "wave", "start": 1, "end": "3"}]}]})",
       "t.json: tracks[1].intervals[0].end: end must be a number"},
      {R"({"text": "wave", "start": 1}]}]})",
       "t.json: tracks[1].intervals[0]: missing key \"end\""},
      {R"({"text": "wave", "start": 1, "end": 3, "bodyparts": ["Right Arm"]}]}]})",
       "t.json: tracks[1].intervals[0].bodyparts[0]: body part \"Right Arm\" is unknown; names are "
       "case-sensitive: write \"right arm\""},
      {R"({"text": "wave", "start": 1, "end": 3, "bodypart": ["head"]}]}]})",
       "tracks[1].intervals[0]: unknown key \"bodypart\""},
      {R"({"text": "  ", "start": 1, "end": 3}]}]})",
       "tracks[1].intervals[0].text: the text is empty"},
      {R"({"text": 5, "start": 1, "end": 3}]}]})", "tracks[1].intervals[0].text: must be a string"},
      {R"({"text": "a", "start": 1, "end": 3, "index": 0}]}]})", "some intervals have \"index\""},
      {R"({"text": "a", "start": 1, "end": 3, "locked": "yes"}]}]})",
       "tracks[1].intervals[0].locked: must be true or false, not a string"},
  };
  for (const Case& c : cases) {
    const std::string m = json_error(head + c.body);
    EXPECT_NE(m.find(c.want), std::string::npos) << m;
  }
  EXPECT_NE(json_error("{\"tracks\": [}").find("t.json:1:13: invalid JSON"), std::string::npos);
  EXPECT_NE(json_error(R"({"fps": 25, "tracks": []})").find("t.json: fps: only 20 fps"),
            std::string::npos);
  EXPECT_NE(json_error(R"({"overlap": -1, "tracks": []})").find("t.json: overlap:"),
            std::string::npos);
  EXPECT_NE(json_error(R"({"timelines": [{"tracks": 3}]})")
                .find("t.json: timelines[0].tracks: must be an array"),
            std::string::npos);
  EXPECT_NE(json_error("\"x\"").find("expected a timeline object"), std::string::npos);
  EXPECT_NE(json_error("{\"tracks\": [], \"x\": \"\xff\"}").find("invalid UTF-8"),
            std::string::npos);
  // Semantic errors after parsing name the interval by its path.
  PythonTieBreaker ties;
  try {
    (void)build_plans(
        parse_timelines(head + R"({"text": "wave", "start": 3, "end": 1}]}]})", "t.json"),
        PlanOptions{}, ties);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "t.json: tracks[1].intervals[0]: start 3.0 s is after end 1.0 s"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace stmc
