// Several timelines in one generation call (issue 25 item 4): with GenerateOptions::seeds each
// timeline gets the motion it gets alone with its seed. The batch is sampled in the same
// denoiser forwards, each timeline's noise drawn from its own stream and put in its places of
// the state (sampler::BatchNoise), so only the larger GEMMs' float rounding differs (bound:
// 1e-4 m on the joints after 10 DDIM steps, the fast path's bound against the torch path), for
// STMC with the shared and the own context and for SINC. A batch of one is the plain call, bit
// for bit. `eval run --batch N` gives the table of --batch 1.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "eval_fixture.h"
#include "evaluator/benchmark_runner.h"
#include "server/generation_job.h"
#include "stmc/engine.h"
#include "stmc/error.h"
#include "test_support.h"

using namespace stmc;

namespace {

std::vector<Timeline> three_timelines() {
  return parse_timelines(
      "walking forward # 0.0 # 7.0 # legs\n"
      "wave the right hand # 3.0 # 5.0 # right arm\n"
      "\n"
      "walk in a circle # 0.0 # 4.0 # legs\n"
      "raise the left arm # 1.0 # 3.0 # left arm\n"
      "\n"
      "jump # 0.0 # 2.5 # legs # spine # head # left arm # right arm\n",
      "three.txt");
}

double max_diff(const std::vector<double>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double e = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) e = std::max(e, std::abs(a[i] - b[i]));
  return e;
}

Engine& shipped() {
  static Engine engine = Engine::load(test::source_dir() + "/models/stmc-small.safetensors");
  return engine;
}

GenerateOptions quick() {
  GenerateOptions o;
  o.sampler = SamplerKind::kDdim;
  o.steps = 10;
  o.cleanup = false;
  return o;
}

}  // namespace

TEST(BatchGeneration, EachTimelineGetsItsMotionAlone) {
  const std::vector<Timeline> tls = three_timelines();
  const std::vector<uint64_t> seeds = {3, 8, 5};
  for (const CropContext ctx : {CropContext::kShared, CropContext::kOwn}) {
    GenerateOptions o = quick();
    o.context = ctx;
    o.seeds = seeds;
    const std::vector<Motion> batch = shipped().generate(tls, o);
    ASSERT_EQ(batch.size(), 3u);
    for (size_t i = 0; i < tls.size(); ++i) {
      GenerateOptions a = quick();
      a.context = ctx;
      a.seed = seeds[i];
      const Motion alone = shipped().generate(tls[i], a);
      ASSERT_EQ(batch[i].n_frames, alone.n_frames) << i;
      const double ej = max_diff(batch[i].joints, alone.joints);
      const double ep = max_diff(batch[i].poses, alone.poses);
      std::printf("[ batch   ] %s context, timeline %zu: max |joints diff| %.2e m, poses %.2e\n",
                  ctx == CropContext::kShared ? "shared" : "own", i, ej, ep);
      EXPECT_LE(ej, 1e-4) << i;
      EXPECT_LE(ep, 1e-3) << i;
    }
    // The seeds matter: timeline 0 with another seed is another motion.
    GenerateOptions other = quick();
    other.context = ctx;
    other.seed = 4;
    EXPECT_GT(max_diff(shipped().generate(tls[0], other).joints, batch[0].joints), 1e-2);
  }
}

TEST(BatchGeneration, SincBatchesEqualAlone) {
  const std::vector<Timeline> tls = three_timelines();
  GenerateOptions o = quick();
  o.mode = GenerationMode::kSinc;
  o.seeds = {11, 12, 13};
  const std::vector<Motion> batch = shipped().generate(tls, o);
  for (size_t i = 0; i < tls.size(); ++i) {
    GenerateOptions a = quick();
    a.mode = GenerationMode::kSinc;
    a.seed = o.seeds[i];
    const double e = max_diff(batch[i].joints, shipped().generate(tls[i], a).joints);
    std::printf("[ batch   ] sinc, timeline %zu: max |joints diff| %.2e m\n", i, e);
    EXPECT_LE(e, 1e-4) << i;
  }
}

TEST(BatchGeneration, ABatchOfOneIsThePlainCall) {
  const Timeline tl = three_timelines().at(1);
  GenerateOptions o = quick();
  o.seeds = {21};
  GenerateOptions a = quick();
  a.seed = 21;
  EXPECT_EQ(max_diff(shipped().generate(std::vector<Timeline>{tl}, o).at(0).joints,
                     shipped().generate(tl, a).joints),
            0.0);
}

TEST(BatchGeneration, SeedsMustMatchTheTimelines) {
  GenerateOptions o = quick();
  o.seeds = {1, 2};
  try {
    shipped().generate(three_timelines(), o);
    FAIL() << "two seeds for three timelines were accepted";
  } catch (const OptionError& e) {
    EXPECT_EQ(e.field(), "seeds");
    EXPECT_NE(std::string(e.what()).find("2 seeds for 3 timelines"), std::string::npos) << e.what();
  }
}

TEST(BatchGeneration, EvalBatchGivesTheTableOfBatchOne) {
  const test::EvalFixture& f = test::eval_fixture();
  const std::string dir = test::temp_dir("eval_batch");
  auto run = [&](int batch) {
    evaluator::BenchmarkRunOptions o;
    o.benchmark = f.manifest;
    o.data_dir = f.data;
    o.model = f.model;
    o.evaluator = f.evaluator;
    o.out_dir = dir + "/b" + std::to_string(batch);
    o.methods = {"stmc", "sinc"};
    o.batch = batch;
    return evaluator::run_benchmark(o);
  };
  const evaluator::BenchmarkRunResult one = run(1), two = run(2);
  ASSERT_EQ(one.rows.size(), two.rows.size());
  for (size_t r = 0; r < one.rows.size(); ++r) {
    const evaluator::MethodRow &a = one.rows[r], &b = two.rows[r];
    EXPECT_EQ(a.method, b.method);
    EXPECT_EQ(a.generated, b.generated);
    EXPECT_NEAR(a.semantic.r1, b.semantic.r1, 1e-9) << a.method;
    EXPECT_NEAR(a.fid, b.fid, 1e-4 * (1 + std::abs(a.fid))) << a.method;
    EXPECT_NEAR(a.trans_cm, b.trans_cm, 1e-3) << a.method;
    if (!std::isnan(a.skate_cm_s) || !std::isnan(b.skate_cm_s)) {  // NaN: no foot on the floor
      EXPECT_NEAR(a.skate_cm_s, b.skate_cm_s, 1e-2) << a.method;
    }
  }
  evaluator::BenchmarkRunOptions bad;
  bad.benchmark = f.manifest;
  bad.batch = 0;
  EXPECT_THROW(evaluator::run_benchmark(bad), OptionError);
}

// The server's batch runner (stmc serve --batch): the jobs' plans sampled in one call give each
// job the motion its single run gives, and each its own diagnostics.
TEST(BatchGeneration, ServerBatchRunnerGivesEachJobItsMotion) {
  const std::vector<Timeline> tls = three_timelines();
  std::vector<server::JobRequest> jobs(2);
  for (size_t i = 0; i < jobs.size(); ++i) {
    jobs[i].timeline = tls[i];
    jobs[i].options = quick();
    jobs[i].options.seed = 40 + i;
    jobs[i].plan = shipped().plan(tls[i], jobs[i].options);
  }
  GenerateOptions o = quick();
  o.seeds = {40, 41};
  const std::vector<server::JobResult> batch =
      server::run_generation_batch(shipped(), {&jobs[0], &jobs[1]}, o);
  ASSERT_EQ(batch.size(), 2u);
  for (size_t i = 0; i < jobs.size(); ++i) {
    const server::JobResult alone = server::run_generation_job(shipped(), jobs[i], jobs[i].options);
    EXPECT_LE(max_diff(batch[i].motion.joints, alone.motion.joints), 1e-4) << i;
    EXPECT_NE(batch[i].diagnostics.find("skating"), std::string::npos) << batch[i].diagnostics;
  }
}
