// Benchmarks (src/eval/benchmark.h): the MTT recipe's invariants, atomic-text coverage on a
// hand-made clip index, the manifest round trip, and the shipped bench/mtt manifests.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "eval/benchmark.h"
#include "stmc/error.h"
#include "test_support.h"

namespace stmc::eval {
namespace {

constexpr BodyPartSet kLegs = body_part_bit(BodyPart::kLegs);
constexpr BodyPartSet kLeft = body_part_bit(BodyPart::kLeftArm);
constexpr BodyPartSet kRight = body_part_bit(BodyPart::kRightArm);
constexpr BodyPartSet kHead = body_part_bit(BodyPart::kHead);

// The recipe's structure (spec §9) on one timeline; returns the placement.
std::string check_mtt_structure(const Timeline& tl, const std::vector<AtomicText>& texts,
                                double max_s) {
  EXPECT_EQ(tl.intervals.size(), 3u);
  if (tl.intervals.size() != 3) return "";
  const auto &a = tl.intervals[0], &b = tl.intervals[1], &c = tl.intervals[2];
  EXPECT_DOUBLE_EQ(a.start, 0.0);
  EXPECT_DOUBLE_EQ(a.end, b.start);  // consecutive on the first track
  EXPECT_LE(a.end - a.start, max_s + 1e-9);
  EXPECT_LE(b.end - b.start, max_s + 1e-9);
  EXPECT_LE(c.end - c.start, max_s + 1e-9);
  EXPECT_LT(c.start, c.end);
  EXPECT_GE(c.start, 0.0);
  EXPECT_LE(c.end, b.end + 1e-9);
  EXPECT_NE(a.text, b.text);
  for (const auto* iv : {&a, &b, &c}) {  // texts and parts are atomic texts'
    bool found = false;
    for (const auto& t : texts) found = found || (t.text == iv->text && t.parts == iv->bodyparts);
    EXPECT_TRUE(found) << iv->text;
  }
  BodyPartSet under = 0;
  std::string place;
  if (c.end <= a.end + 1e-9) {
    under = a.bodyparts, place = "left";
  } else if (c.start >= a.end - 1e-9) {
    under = b.bodyparts, place = "right";
  } else {
    under = a.bodyparts | b.bodyparts, place = "both";
  }
  EXPECT_EQ(c.bodyparts & under, 0) << c.text << " under " << place;
  return place;
}

TEST(MttRecipe, StructureDeterminismAndPlacements) {
  const std::vector<AtomicText> texts = {{"walk", kLegs},      {"run", kLegs},
                                         {"wave left", kLeft}, {"wave right", kRight},
                                         {"look", kHead},      {"wave both", kLeft | kRight}};
  MttRecipe r;
  r.count = 300;
  const std::vector<Timeline> a = sample_mtt_timelines(texts, r);
  ASSERT_EQ(a.size(), 300u);
  std::map<std::string, int> places;
  for (const auto& tl : a) ++places[check_mtt_structure(tl, texts, r.max_s)];
  EXPECT_GT(places["left"], 60);  // weights 2 + bonus share, of 7
  EXPECT_GT(places["right"], 60);
  EXPECT_GT(places["both"], 10);
  // Same seed, same file; another seed, another one.
  EXPECT_EQ(write_timelines_text(a), write_timelines_text(sample_mtt_timelines(texts, r)));
  r.seed = 99;
  EXPECT_NE(write_timelines_text(a), write_timelines_text(sample_mtt_timelines(texts, r)));
  // Texts that leave nothing complementary cannot make a timeline.
  r.count = 5;
  EXPECT_THROW(sample_mtt_timelines({{"x", kAllBodyParts}, {"y", kAllBodyParts}, {"z", kLegs}}, r),
               Error);
}

TEST(TextCoverage, CaptionsLabelsMirrorsAndTestClips) {
  data::ClipIndex ix;
  auto clip = [](std::string id, std::string split, std::string key, int n,
                 std::vector<std::string> caps) {
    data::IndexedClip c;
    c.id = std::move(id);
    c.split = std::move(split);
    c.action_key = std::move(key);
    c.n_frames = n;
    for (auto& t : caps) c.captions.push_back({t, 0});
    return c;
  };
  ix.clips = {clip("a", "train", "wave (left)", 50, {"wave with the left hand", "x"}),
              clip("b", "train", "wave (left)", 50, {"wave with the left hand"}),
              clip("c", "train", "wave (right)", 50, {"wave with the left hand"}),  // minority
              clip("d", "test", "wave (left)", 300, {"somebody waves"}),
              clip("e", "test", "wave (right)", 40, {"y"}),
              clip("f", "train", "crouch", 40, {"perform a squat"}),
              clip("g", "test", "wave (left)", 300, {"z"})};
  ix.clips.back().reversed = true;  // a time-reversed copy: training data, never ground truth
  const auto cov = text_coverage(
      ix, {{"wave with the left hand", kLeft}, {"perform a squat", kLegs}, {"bow", kHead}}, 200);
  ASSERT_EQ(cov.size(), 3u);
  EXPECT_EQ(cov[0].action_key, "wave (left)");
  EXPECT_EQ(cov[0].caption_clips, 3);
  ASSERT_EQ(cov[0].ground_truth.size(), 1u);  // test clip d only (by label, not caption; not g)
  EXPECT_EQ(cov[0].ground_truth[0].clip, "d");
  EXPECT_EQ(cov[0].ground_truth[0].start, 50);  // the middle 200 of 300 frames
  EXPECT_EQ(cov[0].ground_truth[0].end, 250);
  EXPECT_TRUE(cov[0].covered());
  EXPECT_FALSE(cov[1].covered());
  EXPECT_EQ(cov[1].reason(), "no test clip of \"crouch\"");
  EXPECT_EQ(cov[2].reason(), "no caption in the data");
  EXPECT_EQ(data::swap_left_right("wave (left)+raise (right)"), "wave (right)+raise (left)");
}

TEST(BenchmarkManifest, RoundTripAndGoldenPaths) {
  const std::string dir = test::temp_dir("bench_manifest");
  Benchmark b;
  b.name = "t";
  b.timelines = "t.txt";
  TextCoverage c;
  c.text = {"walk", kLegs};
  c.action_key = "walk";
  c.ground_truth = {{"clipA", 0, 40}};
  b.texts = {c, c};
  b.texts[1].text.text = "run";
  TextCoverage u;
  u.text = {"bow", kHead};
  b.uncovered = {u};
  b.save(dir + "/t.json");
  core::write_file_atomic(dir + "/t.txt", "walk # 0.0 # 2.0 # legs\nrun # 2.0 # 4.0 # legs\n");
  const Benchmark r = Benchmark::load(dir + "/t.json");
  EXPECT_EQ(r.to_json(), b.to_json());
  EXPECT_EQ(r.text_index("run"), 1);
  EXPECT_EQ(r.text_index("bow"), -1);
  EXPECT_EQ(r.read_timelines().size(), 1u);
  // A manifest without ground truth or of another format is refused.
  core::write_file_atomic(dir + "/bad.json", "{\"format\": \"other\"}");
  EXPECT_THROW(Benchmark::load(dir + "/bad.json"), Error);
}

TEST(ShippedBenchmarks, FilesFollowTheRecipe) {
  namespace fs = std::filesystem;
  const std::string dir = test::source_dir() + "/bench/mtt";
  int n_manifests = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".json") continue;
    const Benchmark b = Benchmark::load(e.path().string());
    ++n_manifests;
    EXPECT_GE(b.texts.size(), 3u) << e.path();
    if (b.timelines.rfind("golden:", 0) == 0) {
      // The paper's file, read in place: 500 timelines of 3 intervals.
      const auto tls = b.read_timelines();
      EXPECT_EQ(tls.size(), 500u);
      continue;
    }
    std::vector<AtomicText> texts;
    for (const auto& t : b.texts) texts.push_back(t.text);
    const auto tls = b.read_timelines();
    EXPECT_EQ(tls.size(), 500u) << e.path();
    for (const auto& tl : tls) check_mtt_structure(tl, texts, 9.2);
    std::printf("[ bench   ] %s: %zu timelines, %zu covered texts, %zu not covered\n",
                b.name.c_str(), tls.size(), b.texts.size(), b.uncovered.size());
  }
  EXPECT_GE(n_manifests, 2);
}

}  // namespace
}  // namespace stmc::eval
