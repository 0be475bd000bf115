// Long timelines (issue 21, item 2 and defect 10): a text interval longer than the model's
// positional table (or its training length) is denoised as overlapping pieces of the same text,
// so every duration validation accepts generates, in every mode, from the engine and the API.
// A tiny random model whose positional table holds 60 motion frames per crop (3 s) makes the
// timelines "long" at a few seconds, so the tests stay fast.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "model/mdm_denoiser.h"
#include "model/model_file.h"
#include "server/api.h"
#include "server/job_queue.h"
#include "stmc/engine.h"
#include "stmc/error.h"
#include "stmc/plan_builder.h"
#include "test_support.h"
#include "tiny_model.h"

using namespace stmc;
using Json = nlohmann::json;

namespace {

constexpr int kMaxLen = 64;  // tokens: 1 time + 1 text + 2 registers + 60 motion frames

const std::vector<std::string> kTexts = {"", "walk in a circle", "wave the right hand",
                                         "walk in a circle while wave the right hand",
                                         "walk in a circle and then wave the right hand"};

std::string short_table_model() {
  static const std::string path = test::make_tiny_model(kTexts, "long_model", kMaxLen, 4, 5);
  return path;
}

// 12 s = 240 frames: four times what one crop of this model holds.
const char* kLong =
    "walk in a circle # 0.0 # 12.0 # legs\n"
    "wave the right hand # 2.0 # 9.0 # right arm\n";

bool all_finite(const Motion& m) {
  for (double v : m.joints) {
    if (!std::isfinite(v)) return false;
  }
  return !m.joints.empty();
}

TEST(LongTimeline, CropCapacityIsTheTableLessTheInfoTokens) {
  const Engine engine = Engine::load(short_table_model());
  EXPECT_EQ(engine.crop_capacity(), kMaxLen - 4);
}

TEST(LongTimeline, LongerThanThePositionalTableGeneratesInEveryMode) {
  Engine engine = Engine::load(short_table_model());
  const Timeline tl = parse_timelines(kLong, "long.txt").at(0);
  for (GenerationMode mode :
       {GenerationMode::kStmc, GenerationMode::kSinc, GenerationMode::kSincLerp,
        GenerationMode::kSingleTrack, GenerationMode::kOneText}) {
    SCOPED_TRACE(static_cast<int>(mode));
    GenerateOptions o;
    o.mode = mode;
    o.seed = 3;
    GenerateStats stats;
    const Motion m = engine.generate(tl, o, &stats);
    // One Text is the reference's baseline: one text, at most 9.8 s (196 frames, still more
    // than the 60 this model's table holds, so it is cut too).
    EXPECT_EQ(m.n_frames, mode == GenerationMode::kOneText ? 196 : 240);
    EXPECT_TRUE(all_finite(m));
    EXPECT_EQ(stats.steps, 4);
  }
}

TEST(LongTimeline, SameSeedSameMotionAndPiecesAreStitched) {
  Engine engine = Engine::load(short_table_model());
  const Timeline tl = parse_timelines(kLong, "long.txt").at(0);
  GenerateOptions o;
  o.seed = 11;
  const Motion a = engine.generate(tl, o);
  const Motion b = engine.generate(tl, o);
  ASSERT_EQ(a.joints.size(), b.joints.size());
  EXPECT_EQ(a.joints, b.joints);
  // Every crop the engine denoised is within the table: the prediction hook sees the crops.
  int max_len = 0, n_text_crops = 0;
  o.on_prediction = [&](const CropPrediction& p) {
    if (p.crop < 0) return;
    max_len = std::max(max_len, p.n_frames);
    if (p.t == engine.timesteps() - 1 && p.text == "walk in a circle") ++n_text_crops;
  };
  (void)engine.generate(tl, o);
  EXPECT_LE(max_len, engine.crop_capacity());
  EXPECT_EQ(n_text_crops, 5);  // 240 frames in pieces of at most 60 - 10
}

TEST(LongTimeline, OverlapTooLargeForTheTableIsAClearError) {
  Engine engine = Engine::load(short_table_model());
  const Timeline tl = parse_timelines(kLong, "long.txt").at(0);
  GenerateOptions o;
  o.overlap_s = 3.0;  // 60 frames: no room left in a 60-frame crop
  const std::string msg = test::error_message_of([&] { engine.generate(tl, o); });
  EXPECT_NE(msg.find("positional table"), std::string::npos) << msg;
}

TEST(LongTimeline, ServerAcceptsAndCompletesALongJob) {
  Engine engine = Engine::load(short_table_model());
  server::JobQueue queue(
      [&](const server::JobRequest& job, const GenerateOptions& o, std::vector<std::string>&) {
        return engine.generate(job.timeline, o);
      },
      server::JobQueueLimits{2, 8});
  server::ApiConfig config;
  config.model_path = short_table_model();
  config.limits = engine.limits();
  server::Api api(config, queue);
  const std::string timeline = R"({"tracks": [{"intervals": [
      {"text": "walk in a circle", "start": 0, "end": 12, "bodyparts": ["legs"]}]}]})";
  // The plan shows the pieces.
  const server::ApiResponse plan =
      api.handle({"POST", "/api/plan", {}, "{\"timeline\": " + timeline + "}"});
  ASSERT_EQ(plan.status, 200) << plan.body;
  const Json pj = Json::parse(plan.body)["plan"];
  ASSERT_TRUE(pj.contains("text_source")) << plan.body;
  EXPECT_EQ(pj["text_source"].size(), 5u);
  // The job runs to the end.
  const server::ApiResponse r =
      api.handle({"POST", "/api/jobs", {}, "{\"timeline\": " + timeline + "}"});
  ASSERT_EQ(r.status, 202) << r.body;
  const std::string id = Json::parse(r.body)["id"];
  Json j;
  for (int i = 0; i < 4000; ++i) {
    j = Json::parse(api.handle({"GET", "/api/jobs/" + id, {}, ""}).body);
    if (j["status"] != "queued" && j["status"] != "running") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(j["status"], "done") << j.dump();
  queue.shutdown();
}

}  // namespace
