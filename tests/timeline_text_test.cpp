// The reference text format: reader details, rejected inputs with their messages, and the
// writer (round trips, byte-exact MTT.txt).
#include <gtest/gtest.h>

#include <cstdio>

#include "core/file_util.h"
#include "stmc/error.h"
#include "stmc/plan_builder.h"
#include "stmc/timeline.h"
#include "test_support.h"

namespace stmc {
namespace {

// The message of the Error(kInvalidInput) thrown by `f`, or "" (and a failure) if none.
template <typename F>
std::string rejection(F f) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "accepted";
  return "";
}

std::string parse_error(const std::string& content) {
  return rejection([&] { (void)parse_timelines(content, "t.txt"); });
}

std::string plan_error(const std::string& content) {
  return rejection([&] {
    PythonTieBreaker ties;
    (void)build_plans(parse_timelines(content, "t.txt"), PlanOptions{}, ties);
  });
}

TimelineInterval iv(const char* text, double start, double end, BodyPartSet bps) {
  TimelineInterval it;
  it.text = text;
  it.start = start;
  it.end = end;
  it.bodyparts = bps;
  return it;
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(TimelineText, ReadsFieldsAliasesAndTracks) {
  const auto tls = parse_timelines(
      "walk # 0 # 8.64 # legs # torso\nwave # 1 # 3 # left hand # neck # head\n"
      "run # 8.64 # 9 # right leg\n",
      "t.txt");
  ASSERT_EQ(tls.size(), 1u);
  const Timeline& t = tls[0];
  ASSERT_EQ(t.intervals.size(), 3u);
  EXPECT_EQ(t.intervals[0].bodyparts,
            body_part_bit(BodyPart::kLegs) | body_part_bit(BodyPart::kSpine));
  EXPECT_EQ(t.intervals[1].bodyparts,
            body_part_bit(BodyPart::kLeftArm) | body_part_bit(BodyPart::kHead));
  EXPECT_DOUBLE_EQ(t.intervals[0].end, 8.64);
  EXPECT_EQ(t.intervals[1].line, 2);
  EXPECT_EQ(t.intervals[2].location, "t.txt:3");
  // Greedy tracks: walk 0, wave overlaps walk -> 1, run touches walk's end -> 0.
  EXPECT_EQ(t.intervals[0].track, 0);
  EXPECT_EQ(t.intervals[1].track, 1);
  EXPECT_EQ(t.intervals[2].track, 0);
  const auto frames = timeline_frame_texts(t);
  EXPECT_EQ(frames[0].end, 172);  // int(20 * 8.64) = int(172.8)
}

TEST(TimelineText, RejectsWithLineAndReason) {
  std::string m = parse_error("walk # 0 # 5 # legs\nwave # 1 # 3 # Left Arm\n");
  EXPECT_TRUE(contains(m, "t.txt:2: body part \"Left Arm\" is unknown")) << m;
  EXPECT_TRUE(contains(m, "write \"left arm\"")) << m;
  m = parse_error("a # 0 # 5 # arms\n");
  EXPECT_TRUE(contains(m, "use one of: left arm, right arm, legs, head, spine")) << m;
  m = parse_error("walk # 0 # 5 # legs #\n");
  EXPECT_TRUE(contains(m, "t.txt:1: empty body-part name")) << m;
  m = parse_error("walk # 5.0\n");
  EXPECT_TRUE(contains(m, "needs at least `text # start_seconds # end_seconds`")) << m;
  m = parse_error("a # 0 # 2 # legs\n \t\nb # 0 # 3 # legs\n");
  EXPECT_TRUE(contains(m, "t.txt:2:") &&
              contains(m, "separator between timelines must be an empty line"))
      << m;
  m = parse_error("a # 0 # nan # legs\n");
  EXPECT_TRUE(contains(m, "end time \"nan\" is not a finite number")) << m;
  m = parse_error("a # -inf # 2 # legs\n");
  EXPECT_TRUE(contains(m, "start time")) << m;
  m = parse_error("a # zero # 2 # legs\n");
  EXPECT_TRUE(contains(m, "start time \"zero\" is not a number")) << m;
  m = parse_error("a # 0 # 2 # legs\nb\xff # 0 # 3 # legs\n");
  EXPECT_TRUE(contains(m, "t.txt:2: invalid UTF-8 at byte 2 of the line (file offset 18)")) << m;
}

TEST(TimelineText, SemanticRejections) {
  std::string m = plan_error(" # 0 # 2 # legs\n");
  EXPECT_TRUE(contains(m, "t.txt:1: the text is empty")) << m;
  m = plan_error("a # 0 # 2 # legs\nb # 3 # 5 # legs\n");
  EXPECT_TRUE(
      contains(m, "frames 40 to 60, 2.0 s to 3.0 s (between \"a\", t.txt:1, and \"b\", t.txt:2)"))
      << m;
  m = plan_error("a # 0 # 700 # legs\n");
  EXPECT_TRUE(contains(m, "at most 600.0 s")) << m;
  m = plan_error("a # 0 # 1e9 # legs\n");
  EXPECT_TRUE(contains(m, "out of range")) << m;
  std::string many;
  for (int i = 0; i <= kMaxPromptsPerTimeline; ++i)
    many += "t" + std::to_string(i) + " # 0 # 5 # legs\n";
  m = plan_error(many);
  EXPECT_TRUE(contains(m, "at most " + std::to_string(kMaxPromptsPerTimeline))) << m;
  m = plan_error("a # 0 # 0.01 # legs\n");
  EXPECT_TRUE(contains(m, "less than one frame")) << m;
  m = plan_error("a # 0 # 2 # legs\nc # 1 # 1.01 # head\n");
  EXPECT_TRUE(contains(m, "t.txt:2:") && contains(m, "shorter than one frame")) << m;
  // All body parts taken by a later text of the same size (reference: AssertionError).
  m = plan_error("walk # 0 # 5 # legs\nA # 1 # 4 # right arm\nB # 0.5 # 4.5 # right arm\n");
  EXPECT_TRUE(contains(m, "t.txt:2:") && contains(m, "right arm by \"B\"")) << m;
}

TEST(TimelineText, SubFrameIntervalAcceptedWhereTheReferenceIs) {
  // 0.0-0.01 s is frames 0-0; its end coincides with a real change, as in MTT_singletrack.
  const auto tls = parse_timelines(
      "a # 0.0 # 0.01 # head\nb # 0.01 # 5 # head # left arm\nc # 0 # 5 # legs\n", "t.txt");
  PythonTieBreaker ties;
  const Plan p = build_plan(tls[0], PlanOptions{}, ties);
  EXPECT_EQ(p.lengths[0], 5);  // [0,0) extended to [0,5)
}

TEST(TimelineText, WriterFormatAndRoundTrip) {
  Timeline t;
  t.intervals.push_back(iv("walk", 0.0, 9.62,
                           body_part_bit(BodyPart::kLegs) | body_part_bit(BodyPart::kSpine) |
                               body_part_bit(BodyPart::kRightArm)));
  t.intervals.push_back(iv("wave", 0.47, 4.91, body_part_bit(BodyPart::kLeftArm)));
  const std::string text = write_timelines_text({t});
  EXPECT_EQ(text,
            "walk # 0.0 # 9.62 # legs # right arm # spine\nwave # 0.47 # 4.91 # left arm\n\n");
  TextWriteOptions trunc;
  trunc.truncate_to_centiseconds = true;  // int(9.62*100)/100 = 9.61, as sampling_timelines.py
  EXPECT_TRUE(contains(write_timelines_text({t}, trunc), "# 9.61 #"));
  const auto back = parse_timelines(text, "w.txt");
  ASSERT_EQ(back.size(), 1u);
  ASSERT_EQ(back[0].intervals.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back[0].intervals[i].text, t.intervals[i].text);
    EXPECT_EQ(back[0].intervals[i].start, t.intervals[i].start);
    EXPECT_EQ(back[0].intervals[i].end, t.intervals[i].end);
    EXPECT_EQ(back[0].intervals[i].bodyparts, t.intervals[i].bodyparts);
  }
  t.intervals[0].text = "a # b";
  EXPECT_TRUE(contains(rejection([&] { (void)write_timelines_text({t}); }), "save as JSON"));
}

TEST(TimelineText, GoldenFilesRoundTripByteExact) {
  int n_timelines = 0;
  for (const char* rel :
       {"mtt/MTT.txt", "mtt/baselines/MTT_singletrack.txt", "mtt/baselines/MTT_onetext.txt"}) {
    const std::string bytes = core::read_file(test::golden_path(rel));
    const auto tls = parse_timelines(bytes, rel);
    EXPECT_EQ(write_timelines_text(tls), bytes) << rel;
    n_timelines += static_cast<int>(tls.size());
  }
  std::printf("[ golden  ] %d timelines of MTT and its baselines written back byte-exact\n",
              n_timelines);
}

TEST(TimelineText, NewlinesAndSeparators) {
  for (const char* content :
       {"a # 0 # 2 # legs\r\n\r\nb # 0 # 3 # legs", "a # 0 # 2 # legs\r\rb # 0 # 3 # legs\r",
        "\n\na # 0 # 2 # legs\n\n\n\nb # 0 # 3 # legs\n\n"}) {
    const auto tls = parse_timelines(content, "t.txt");
    ASSERT_EQ(tls.size(), 2u) << content;
    EXPECT_EQ(tls[1].intervals[0].text, "b");
    EXPECT_EQ(tls[1].index, 1);
  }
  EXPECT_TRUE(parse_timelines("", "t.txt").empty());
  EXPECT_TRUE(parse_timelines("\n\n", "t.txt").empty());
  // A UTF-8 byte-order mark is not part of the first text.
  EXPECT_EQ(parse_timelines("\xEF\xBB\xBFwalk # 0 # 2 # legs\n", "t.txt")[0].intervals[0].text,
            "walk");
}

}  // namespace
}  // namespace stmc
