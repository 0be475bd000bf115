// The engine end to end with a tiny random model the test makes (no weights in the repo):
// timeline -> plan -> texts -> sampler -> decode, for every mode, and `stmc generate`.
#include "stmc/engine.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "core/file_util.h"
#include "engine/torch_runtime.h"
#include "model/mdm_denoiser.h"
#include "model/model_file.h"
#include "stmc/error.h"
#include "stmc/motion_files.h"
#include "test_support.h"
#include "tiny_model.h"

using namespace stmc;

namespace {

const char* kTimeline =
    "walk in a circle # 0.0 # 3.0 # legs\n"
    "wave the right hand # 1.0 # 2.0 # right arm\n";

// The tiny model with an embedded table of the texts these tests need.
std::string tiny_model_path() {
  static const std::string path = test::make_tiny_model(
      {"", "walk in a circle", "wave the right hand", "walk in a circle while wave the right hand",
       "walk in a circle and then wave the right hand"},
      "engine_model");
  return path;
}

Timeline timeline() {
  return parse_timelines(kTimeline, "test.txt").at(0);
}

}  // namespace

TEST(TorchRuntime, ThreadCountReachesOpenBlasToo) {
  // --threads N must bound the BLAS library's own pool too (OpenBLAS's pthreads build keeps one
  // thread per core whatever libtorch's count is).
  if (stmc::engine::blas_thread_setter() == nullptr) GTEST_SKIP() << "the BLAS is not OpenBLAS";
  const int before = at::get_num_threads();
  stmc::engine::configure_torch_threads(2);
  EXPECT_EQ(stmc::engine::blas_threads(), 2);
  EXPECT_EQ(at::get_num_threads(), 2);
  stmc::engine::configure_torch_threads(1);
  EXPECT_EQ(stmc::engine::blas_threads(), 1);
  EXPECT_EQ(at::get_num_threads(), 1);
  stmc::engine::configure_torch_threads(before);
}

TEST(Engine, SameSeedSameMotionEveryMode) {
  Engine engine = Engine::load(tiny_model_path());
  EXPECT_EQ(engine.timesteps(), 10);
  for (const char* mode : {"stmc", "sinc", "sinc-lerp", "onetext", "singletrack"}) {
    GenerateOptions o;
    o.mode = parse_generation_mode(mode);
    o.seed = 4;
    GenerateStats stats;
    const Motion a = engine.generate(timeline(), o, &stats);
    const Motion b = engine.generate(timeline(), o);
    EXPECT_EQ(a.n_frames, 60) << mode;
    EXPECT_EQ(a.joints, b.joints) << mode;
    EXPECT_EQ(stats.steps, 10);
    o.seed = 5;
    const Motion c = engine.generate(timeline(), o);
    EXPECT_NE(a.joints, c.joints) << mode;
  }
}

TEST(Engine, TextbookDdpmRunsAllStepsWithMoreNoise) {
  Engine engine = Engine::load(tiny_model_path());
  // The model file's list of sampler names (model_file.h) is the engine's.
  for (const char* name : stmc::model::kSamplerNames)
    EXPECT_EQ(sampler_kind_name(parse_sampler_kind(name)), name);
  EXPECT_EQ(stmc::test::error_code_of([] { parse_sampler_kind("ddpm2"); }),
            ErrorCode::kInvalidInput);
  GenerateOptions o;
  o.seed = 9;
  GenerateStats stats;
  const Motion ref = engine.generate(timeline(), o);
  o.sampler = SamplerKind::kDdpmTextbook;
  const Motion a = engine.generate(timeline(), o, &stats);
  const Motion b = engine.generate(timeline(), o);
  EXPECT_EQ(stats.steps, 10);  // all of the model's steps, as the reference DDPM
  EXPECT_EQ(a.joints, b.joints);
  EXPECT_NE(a.joints, ref.joints);  // sqrt(β̃) > β̃: a different (noisier) path, same seed
  o.steps = 4;
  EXPECT_THROW(engine.generate(timeline(), o), Error);  // DDPM runs all steps
}

TEST(Engine, DdimBatchProgressAndCancel) {
  Engine engine = Engine::load(tiny_model_path());
  GenerateOptions o;
  o.sampler = SamplerKind::kDdim;
  o.steps = 4;
  int calls = 0;
  o.progress = [&](int, int total) {
    ++calls;
    EXPECT_EQ(total, 4);
  };
  // Two timelines in one batch give what each gives alone (same noise only per batch, so just
  // shapes and finiteness here).
  Timeline shorter = parse_timelines("walk in a circle # 0 # 1.5 # legs\n", "t2").at(0);
  const auto two = engine.generate({timeline(), shorter}, o);
  ASSERT_EQ(two.size(), 2u);
  EXPECT_EQ(two[0].n_frames, 60);
  EXPECT_EQ(two[1].n_frames, 30);
  EXPECT_EQ(calls, 4);
  for (double v : two[1].joints) ASSERT_TRUE(std::isfinite(v));
  std::atomic<bool> cancel{true};
  o.cancel = &cancel;
  try {
    engine.generate(timeline(), o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kCancelled);
  }
}

TEST(Engine, RejectsBadInputBeforeWork) {
  Engine engine = Engine::load(tiny_model_path());
  GenerateOptions o;
  int calls = 0;
  o.progress = [&](int, int) { ++calls; };
  const Timeline unknown = parse_timelines("dance the tango # 0 # 2 # legs\n", "t").at(0);
  EXPECT_THROW(engine.generate(unknown, o), Error);  // text not in the table
  o.steps = 3;                                       // DDPM needs all 10
  EXPECT_THROW(engine.generate(timeline(), o), Error);
  EXPECT_EQ(calls, 0);
  EXPECT_THROW(parse_generation_mode("diffcollage"), Error);
  EXPECT_THROW(parse_sampler_kind("euler"), Error);
  EXPECT_THROW(Engine::load(test::temp_dir("nomodel") + "/missing.safetensors"), Error);
}

TEST(Engine, GenerateCommand) {
  const std::string dir = test::temp_dir("generate_cli");
  core::write_file_atomic(dir + "/t.txt", kTimeline);
  const std::string base =
      test::stmc_binary() + " generate " + dir + "/t.txt --model " + tiny_model_path() + " -q";
  const auto run = [](const std::string& cmd) {
    const int rc = std::system((cmd + " > /dev/null 2>&1").c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  };
  EXPECT_EQ(run(base + " -o " + dir + "/a.npz -o " + dir + "/a.bvh --seed 1"), 0);
  EXPECT_EQ(run(base + " -o " + dir + "/b.npz -o " + dir + "/b.bvh --seed 1"), 0);
  // Same seed, same motion: BVH bytes equal; npz arrays equal (the zip entries carry the
  // write time, so the bytes may differ).
  EXPECT_EQ(core::read_file(dir + "/a.bvh"), core::read_file(dir + "/b.bvh"));
  EXPECT_EQ(load_motion_file(dir + "/a.npz").joints, load_motion_file(dir + "/b.npz").joints);
  EXPECT_EQ(run(base + " -o " + dir + "/d.npz --seed 2"), 0);
  EXPECT_NE(load_motion_file(dir + "/a.npz").joints, load_motion_file(dir + "/d.npz").joints);
  // Bad input: exit 2 and nothing written.
  EXPECT_EQ(run(base + " -o " + dir + "/c.npz --mode nope"), 2);
  EXPECT_EQ(run(base + " -o " + dir + "/c.npz --sampler ddpm --steps 3"), 2);
  EXPECT_EQ(run(base + " -o " + dir + "/c.xyz"), 2);
  EXPECT_FALSE(std::filesystem::exists(dir + "/c.npz"));
}

TEST(Engine, PredictionHookSeesEveryCropAndTheCombine) {
  Engine engine = Engine::load(tiny_model_path());
  GenerateOptions o;
  o.seed = 2;
  const Motion plain = engine.generate(timeline(), o);
  struct Seen {
    int t, crop, start, n_frames, n_features;
    std::string text;
    std::vector<float> x0;
  };
  std::vector<Seen> seen;
  o.on_prediction = [&](const CropPrediction& p) {
    seen.push_back(
        {p.t, p.crop, p.start, p.n_frames, p.n_features, p.text,
         std::vector<float>(p.x0, p.x0 + static_cast<size_t>(p.n_frames) * p.n_features)});
  };
  const Motion hooked = engine.generate(timeline(), o);
  EXPECT_EQ(plain.joints, hooked.joints) << "the hook only looks";
  // 10 steps x (4 crops: two texts, two transitions + the combine).
  ASSERT_EQ(seen.size(), 50u);
  EXPECT_EQ(seen.front().t, 9);
  EXPECT_EQ(seen.back().t, 0);
  EXPECT_EQ(seen[4].crop, -1);
  EXPECT_EQ(seen[4].n_frames, 60);
  EXPECT_EQ(seen[0].text, "walk in a circle");
  EXPECT_EQ(seen[1].text, "wave the right hand");
  EXPECT_EQ(seen[2].text, "");
  // Inside the wave, away from its transitions, the combine's right arm is the wave crop's.
  const Seen& wave = seen[45 + 1];
  const Seen& combined = seen[49];
  ASSERT_EQ(wave.crop, 1);
  const int frame = 30;  // 1.5 s
  ASSERT_GE(frame, wave.start);
  ASSERT_LT(frame, wave.start + wave.n_frames);
  const int f_wrist = 136 + 3 * (21 - 1) + 2;  // right wrist local z
  const int f_pelvis_height = 0;               // legs: the walk crop's
  EXPECT_NEAR(combined.x0[static_cast<size_t>(frame) * 205 + f_wrist],
              wave.x0[static_cast<size_t>(frame - wave.start) * 205 + f_wrist], 1e-5);
  EXPECT_NEAR(combined.x0[static_cast<size_t>(frame) * 205 + f_pelvis_height],
              seen[45].x0[static_cast<size_t>(frame) * 205 + f_pelvis_height], 1e-5);
  EXPECT_GT(std::abs(wave.x0[static_cast<size_t>(frame - wave.start) * 205 + f_pelvis_height] -
                     seen[45].x0[static_cast<size_t>(frame) * 205 + f_pelvis_height]),
            0.0f)
      << "the two crops predict different legs, so the check above can fail";
}
