// `stmc eval` with libtorch: the evaluator file round trip, its retrieval report, and the
// benchmark runner end to end on a tiny benchmark with a tiny random generator and evaluator
// (table and JSON structure, the resume from the per-timeline cache, a settings change).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "eval/benchmark.h"
#include "eval_fixture.h"
#include "evaluator/benchmark_runner.h"
#include "evaluator/evaluator.h"
#include "evaluator/evaluator_file.h"
#include "evaluator/evaluator_retrieval.h"
#include "evaluator/prompt_scores.h"
#include "io/safetensors.h"
#include "model/mdm_denoiser.h"
#include "model/model_file.h"
#include "motion/smplrifke.h"
#include "motion/synthetic_motion.h"
#include "stmc/error.h"
#include "test_support.h"

using namespace stmc;
using nlohmann::json;

namespace {

using Fixture = test::EvalFixture;
using test::kTimelines;
const Fixture& fixture() {
  return test::eval_fixture();
}

evaluator::BenchmarkRunOptions options(const std::string& out) {
  const Fixture& f = fixture();
  evaluator::BenchmarkRunOptions o;
  o.benchmark = f.manifest;
  o.data_dir = f.data;
  o.model = f.model;
  o.evaluator = f.evaluator;
  o.out_dir = out;
  o.methods = {"stmc", "sinc", "onetext", "singletrack"};
  return o;
}

TEST(Evaluator, FileRoundTripAndEmbeddings) {
  const Fixture& f = fixture();
  const evaluator::Evaluator ev = evaluator::Evaluator::load(f.evaluator);
  EXPECT_EQ(ev.dim(), 8);
  const eval::Embeddings t = ev.embed_texts({"walk in a circle", "wave the right hand", "!!"});
  ASSERT_EQ(t.size(), 3);
  for (int i = 0; i < 3; ++i) {
    double n = 0;
    for (int d = 0; d < 8; ++d) n += t.row(i)[d] * t.row(i)[d];
    EXPECT_NEAR(n, 1.0, 1e-5);  // unit length, also for a text without words
  }
  // A window embeds the same alone and in a padded batch (the mask works, pooling included).
  std::vector<float> a(37 * 205), b(90 * 205);
  for (size_t i = 0; i < a.size(); ++i) a[i] = std::sin(0.01f * i);
  for (size_t i = 0; i < b.size(); ++i) b[i] = std::cos(0.02f * i);
  const eval::Embeddings one = ev.embed_motions({a});
  const eval::Embeddings two = ev.embed_motions({b, a});
  for (int d = 0; d < 8; ++d) EXPECT_NEAR(one.row(0)[d], two.row(1)[d], 1e-5);
  EXPECT_EQ(ev.unknown_words("walk to the moon"), (std::vector<std::string>{"to", "moon"}));
  EXPECT_THROW(ev.embed_motions({std::vector<float>(100)}), Error);
  // The generator's file is not an evaluator.
  EXPECT_THROW(evaluator::Evaluator::load(f.model), Error);
}

TEST(Evaluator, RetrievalReportCountsAndChance) {
  const Fixture& f = fixture();
  const evaluator::Evaluator ev = evaluator::Evaluator::load(f.evaluator);
  const eval::Benchmark b = eval::Benchmark::load(f.manifest);
  const data::ClipIndex ix = data::ClipIndex::load(f.data);
  const data::FeatureStore fs = data::FeatureStore::load(f.data);
  const evaluator::RetrievalReport r = evaluator::evaluator_retrieval(ev, b, ix, fs);
  EXPECT_EQ(r.texts, 3);
  EXPECT_EQ(r.clips, 3);
  EXPECT_NEAR(r.m2t_chance_r1, 100.0 / 3, 1e-9);  // one correct text of three
  EXPECT_NEAR(r.m2t_chance_r3, 100.0, 1e-9);
  EXPECT_NEAR(r.m2t_r3, 100.0, 1e-9);  // every text is in the top 3 of 3
  EXPECT_GE(r.m2t_r1, 0.0);
  EXPECT_LE(r.m2t_r1, 100.0);
  EXPECT_NE(r.markdown().find("motion → text"), std::string::npos);
}

TEST(BenchmarkRunner, TableJsonAndResume) {
  const std::string out = test::temp_dir("eval_run_out");
  int last_done = -1, last_total = -1;
  evaluator::BenchmarkRunOptions o = options(out);
  o.progress = [&](int d, int t, const std::string&) { last_done = d, last_total = t; };
  const evaluator::BenchmarkRunResult r = evaluator::run_benchmark(o);
  EXPECT_EQ(last_total, 8);  // 2 timelines x 4 methods
  EXPECT_EQ(last_done, 8);
  ASSERT_EQ(r.rows.size(), 5u);
  EXPECT_EQ(r.rows[0].method, "ground truth");
  EXPECT_DOUBLE_EQ(r.rows[0].fid, 0.0);
  EXPECT_EQ(r.rows[0].semantic.count, 3);
  for (size_t i = 1; i < r.rows.size(); ++i) {
    const auto& row = r.rows[i];
    EXPECT_EQ(row.method, o.methods[i - 1]);
    EXPECT_EQ(row.timelines, 2);
    EXPECT_EQ(row.generated, 2);
    EXPECT_EQ(row.semantic.count, 5) << row.method;  // 6 crops, "jump" not covered
    EXPECT_EQ(row.uncovered_crops, 1) << row.method;
    EXPECT_TRUE(std::isfinite(row.fid)) << row.method;
    EXPECT_GE(row.fid, -1e-9) << row.method;
    EXPECT_TRUE(std::isfinite(row.trans_cm)) << row.method;
    EXPECT_GE(row.semantic.r3, row.semantic.r1);
    EXPECT_GT(row.semantic.m2t, 0.0);
    EXPECT_LT(row.semantic.m2t, 1.0);
  }
  // Markdown: the header and one line per row, ground truth first.
  EXPECT_NE(r.markdown.find("| method | R@1 | R@3 | M2T | M2M | FID+ | Trans (cm)"),
            std::string::npos);
  EXPECT_LT(r.markdown.find("| ground truth |"), r.markdown.find("| stmc |"));
  EXPECT_NE(r.markdown.find("5 of 6 crops per method have a covered text"), std::string::npos)
      << r.markdown;
  // JSON on disk equals the returned one and has every row with its metrics.
  const json j = json::parse(core::read_file(out + "/results.json"));
  EXPECT_EQ(j.dump(1) + "\n", r.json);
  ASSERT_EQ(j.at("rows").size(), 5u);
  for (const char* k : {"r1", "r3", "m2t", "m2m", "fid", "trans_cm", "skate_cm_s", "seam_jerk"})
    EXPECT_TRUE(j.at("rows")[1].contains(k)) << k;
  EXPECT_TRUE(std::filesystem::exists(out + "/stmc/0001.safetensors"));

  // Resume: everything from the cache, the same numbers.
  evaluator::BenchmarkRunOptions o2 = options(out);
  const evaluator::BenchmarkRunResult r2 = evaluator::run_benchmark(o2);
  for (size_t i = 1; i < r2.rows.size(); ++i) EXPECT_EQ(r2.rows[i].generated, 0);
  EXPECT_EQ(r2.markdown, r.markdown);
  // An interrupted run: a missing file is generated again, the rest reused.
  std::filesystem::remove(out + "/sinc/0000.safetensors");
  const evaluator::BenchmarkRunResult r3 = evaluator::run_benchmark(o2);
  EXPECT_EQ(r3.rows[2].generated, 1);
  EXPECT_EQ(r3.rows[1].generated, 0);
  // Other settings do not reuse the cache.
  o2.guidance = 1.5;
  o2.methods = {"stmc"};
  o2.limit = 1;
  const evaluator::BenchmarkRunResult r4 = evaluator::run_benchmark(o2);
  ASSERT_EQ(r4.rows.size(), 2u);
  EXPECT_EQ(r4.rows[1].generated, 1);
  EXPECT_EQ(r4.rows[1].timelines, 1);
  // A --limit run writes its own tables and leaves the whole run's in place.
  EXPECT_EQ(json::parse(core::read_file(out + "/results-limit1.json")).at("limit").get<int>(), 1);
  EXPECT_EQ(json::parse(core::read_file(out + "/results.json")).at("limit").get<int>(), 0);
  EXPECT_TRUE(std::filesystem::exists(out + "/results-limit1.md"));
  // --cleanup measures the cleaned motions from the same cache, in tables of their own.
  o2.cleanup = true;
  const evaluator::BenchmarkRunResult r5 = evaluator::run_benchmark(o2);
  EXPECT_EQ(r5.rows[1].generated, 0) << "the cache holds the motions as decoded";
  const json c = json::parse(core::read_file(out + "/results-limit1-cleanup.json"));
  EXPECT_TRUE(c.at("cleanup").at("feet").get<bool>());
  EXPECT_EQ(c.at("cleanup").at("skeleton"), "rotations");
  EXPECT_TRUE(c.at("rows")[1].contains("penetration_cm"));
  EXPECT_TRUE(json::parse(core::read_file(out + "/results-limit1.json")).at("cleanup").is_null());
}

TEST(BenchmarkRunner, RejectsBadInputBeforeWork) {
  const std::string out = test::temp_dir("eval_run_bad");
  evaluator::BenchmarkRunOptions o = options(out);
  o.methods = {"stmc", "diffusion"};
  EXPECT_THROW(evaluator::run_benchmark(o), Error);
  EXPECT_FALSE(std::filesystem::exists(out + "/stmc"));
  o = options(out);
  o.evaluator = fixture().model;
  EXPECT_THROW(evaluator::run_benchmark(o), Error);
}

// A features file shorter than its index.json says (its "n_frames" agrees with the clips) is
// an error naming the clip and the files before any row is read, not a read past the end.
TEST(BenchmarkRunner, FeaturesShorterThanTheIndex) {
  const Fixture& f = fixture();
  const std::string data = test::temp_dir("eval_run_short") + "/data";
  std::filesystem::create_directories(data);
  for (const char* name : {"index.json", "stats.safetensors"})
    std::filesystem::copy_file(f.data + "/" + name, data + "/" + name);
  const io::SafeTensors full = io::SafeTensors::load(f.data + "/features.safetensors");
  const std::vector<float> rows = full.get("features").to_f32();
  io::SafeTensors cut;
  cut.add("features",
          io::TensorData::from_f32({100, 205}, {rows.begin(), rows.begin() + 100 * 205}));
  cut.save(data + "/features.safetensors");
  const data::ClipIndex ix = data::ClipIndex::load(data);  // its own row count agrees
  const data::FeatureStore fs = data::FeatureStore::load(data);
  std::string msg;
  try {
    data::check_clip_rows(ix, fs, data);
  } catch (const Error& e) {
    msg = e.what();
  }
  EXPECT_NE(msg.find("clip c1: rows [offset, offset + n_frames) outside the 100 rows of " + data +
                     "/features.safetensors"),
            std::string::npos)
      << msg;
  const std::string out = test::temp_dir("eval_run_short_out");
  evaluator::BenchmarkRunOptions o = options(out);
  o.data_dir = data;
  EXPECT_EQ(test::error_code_of([&] { evaluator::run_benchmark(o); }), ErrorCode::kFormat);
  EXPECT_FALSE(std::filesystem::exists(out + "/stmc"));
  // The full folder passes the same check.
  data::check_clip_rows(data::ClipIndex::load(f.data), data::FeatureStore::load(f.data), f.data);
}

// A ground-truth window past its clip's end is named, not read.
TEST(Evaluator, RetrievalRejectsAWindowOutsideTheClip) {
  const Fixture& f = fixture();
  const evaluator::Evaluator ev = evaluator::Evaluator::load(f.evaluator);
  eval::Benchmark b = eval::Benchmark::load(f.manifest);
  b.texts[0].ground_truth[0].end = 61;  // c0 has 60 frames
  const data::ClipIndex ix = data::ClipIndex::load(f.data);
  const data::FeatureStore fs = data::FeatureStore::load(f.data);
  std::string msg;
  try {
    evaluator::evaluator_retrieval(ev, b, ix, fs);
  } catch (const Error& e) {
    msg = e.what();
  }
  EXPECT_NE(msg.find("ground-truth window of \"c0\" outside the clip"), std::string::npos) << msg;
}

}  // namespace

TEST(PromptScorer, CalibrationAndPercentiles) {
  const Fixture& f = fixture();
  const std::string cal = test::temp_dir("prompt_scorer") + "/cal.safetensors";
  EXPECT_EQ(evaluator::write_calibration(f.data, f.evaluator, cal), 3);  // 3 test clips, 1 caption
  const evaluator::PromptScorer scorer = evaluator::PromptScorer::load(f.evaluator, cal);
  const Timeline tl =
      parse_timelines("walk in a circle # 0 # 2 # legs\nwave the right hand # 1 # 3 # right arm\n",
                      "t")
          .front();
  const Motion m = motion::make_synthetic_motion("walk", 60);
  eval::MotionDiagnostics d = eval::diagnose_motion(m, tl, nullptr);
  ASSERT_EQ(d.prompts.size(), 2u);
  EXPECT_TRUE(std::isnan(d.prompts[0].score));  // nothing scored yet
  scorer.score(m, tl, d);
  for (const auto& p : d.prompts) {
    EXPECT_TRUE(std::isfinite(p.score));
    EXPECT_GE(p.score, -1.0);
    EXPECT_LE(p.score, 1.0);
    EXPECT_EQ(p.reference_clips, 3);  // fewer captions than kReferenceClips: all of them
    // The percentile is the share of the three calibration scores below the prompt's.
    EXPECT_TRUE(p.percentile == 0 || std::abs(p.percentile - 100.0 / 3) < 1e-9 ||
                std::abs(p.percentile - 200.0 / 3) < 1e-9 || p.percentile == 100)
        << p.percentile;
  }
  // A prompt longer than the evaluator's clips (here 30 s) is scored over 10 s windows.
  const Timeline long_tl = parse_timelines("walk in a circle # 0 # 30 # legs\n", "t").front();
  const Motion long_m = motion::make_synthetic_motion("walk", 600);
  eval::MotionDiagnostics dl = eval::diagnose_motion(long_m, long_tl, nullptr);
  scorer.score(long_m, long_tl, dl);
  EXPECT_TRUE(std::isfinite(dl.prompts[0].score));
  // A calibration of another evaluator (here: the generator file's size) is refused.
  const std::string msg =
      test::error_message_of([&] { evaluator::PromptScorer::load(f.model, cal); });
  EXPECT_FALSE(msg.empty());
  const std::string msg2 =
      test::error_message_of([&] { evaluator::PromptScorer::load(f.evaluator, f.model); });
  EXPECT_NE(msg2.find("not an evaluator calibration"), std::string::npos) << msg2;
}
