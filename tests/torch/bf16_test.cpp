// bf16 mode (GenerateOptions::precision, issue 25 item 1): the denoiser's bf16 GEMMs against its
// float32 path, on a CPU with AVX512-BF16 or AMX (skipped with the reason elsewhere); the
// float32 path unchanged by a bf16 request; the option's names and its refusal on a CPU
// without bf16 (STMC_NO_BF16=1 stands in for one) through the engine, the CLI and the API.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/cpu_features.h"
#include "core/file_util.h"
#include "model/mdm_denoiser.h"
#include "server/api.h"
#include "server/job_queue.h"
#include "stmc/engine.h"
#include "stmc/error.h"
#include "test_support.h"
#include "tiny_model.h"

using namespace stmc;

namespace {

// The x0 prediction's relative error (Frobenius) that bf16 may add: measured 1.25e-3 (tiny,
// 1 layer) and 1.77e-3 (2 layers) on random weights, 1.5e-3 on the joints after 10 steps.
constexpr double kMaxRelError = 2e-2;

#define SKIP_WITHOUT_BF16()                                                                     \
  do {                                                                                          \
    if (!core::cpu_has_bf16())                                                                  \
      GTEST_SKIP() << "this CPU has no AVX512-BF16 or AMX-BF16 (or STMC_NO_BF16 is set): bf16 " \
                      "mode is refused here";                                                   \
  } while (0)

const char* kTimelineText = "walk in a circle # 0 # 2 # legs\n";
const char* kReason =
    "bf16 needs a CPU with AVX512-BF16 or AMX-BF16 instructions, which this one lacks; use fp32";

std::string tiny_model_path() {
  static const std::string path = test::make_tiny_model({"", "walk in a circle"}, "bf16_test");
  return path;
}

sampler::DenoiserInput batch(const model::MdmConfig& c) {
  torch::manual_seed(5);
  const int64_t b = 4, l = 30;
  const std::vector<int64_t> frames = {30, 30, 17, 6};
  sampler::DenoiserInput in{torch::randn({b, l, 205}), torch::zeros({b, l}, torch::kBool),
                            torch::tensor({3, 50, 99, 0}, torch::kInt64),
                            torch::randn({b, c.n_text_tokens, c.tx_dim}),
                            torch::ones({b, c.n_text_tokens}, torch::kBool)};
  for (int64_t i = 0; i < b; ++i) in.mask[i].narrow(0, 0, frames[i]).fill_(true);
  return in;
}

double relative_error(const torch::Tensor& y, const torch::Tensor& ref) {
  return ((y - ref).norm() / ref.norm()).item<double>();
}

// Sets an environment variable for the scope of one test.
struct ScopedEnv {
  ScopedEnv(const char* name, const char* value) : name_(name) { setenv(name, value, 1); }
  ~ScopedEnv() { unsetenv(name_); }
  const char* name_;
};

}  // namespace

TEST(Bf16, ParsesTheNamesAndRejectsOthers) {
  EXPECT_EQ(parse_precision("fp32"), Precision::kFp32);
  EXPECT_EQ(parse_precision("bf16"), Precision::kBf16);
  EXPECT_EQ(precision_name(Precision::kFp32), "fp32");
  EXPECT_EQ(precision_name(Precision::kBf16), "bf16");
  for (const char* bad : {"fp16", "BF16", "", "float32"}) {
    try {
      parse_precision(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const OptionError& e) {
      EXPECT_EQ(e.field(), "precision");
      EXPECT_EQ(e.reason(), "unknown precision '" + std::string(bad) + "' (expected fp32 or bf16)");
    }
  }
  EXPECT_EQ(GenerateOptions().precision, Precision::kFp32);  // the default
}

TEST(Bf16, TinyModelPredictsX0WithinToleranceOfFp32) {
  SKIP_WITHOUT_BF16();
  for (const int layers : {1, 2}) {
    SCOPED_TRACE(layers);
    model::MdmConfig c;  // the tiny test model's architecture (tiny_model.h), then 2 layers
    c.latent_dim = 32, c.num_layers = layers, c.num_heads = 4, c.ff_size = 48;
    c.n_text_tokens = 1;
    auto m = model::MdmModel::random(c, 3);
    const sampler::DenoiserInput in = batch(c);
    const torch::Tensor y32 = m->forward(in);
    m->set_bf16(true);
    ASSERT_TRUE(m->bf16());
    const torch::Tensor y16 = m->forward(in);
    const double rel = relative_error(y16, y32);
    std::printf("[ bf16    ] %d layer(s): x0 relative error %.2e (tolerance %.0e)\n", layers, rel,
                kMaxRelError);
    EXPECT_LT(rel, kMaxRelError);
    EXPECT_GT(rel, 1e-6) << "bf16 on, yet the output equals fp32's: the bf16 path did not run";
    EXPECT_EQ(y16.scalar_type(), torch::kFloat32);
    // Padded frames stay exactly zero.
    EXPECT_EQ(y16[3].narrow(0, 6, 24).abs().max().item<float>(), 0.0f);
    // Switched off, the float32 path again, bit for bit.
    m->set_bf16(false);
    EXPECT_FALSE(m->bf16());
    EXPECT_TRUE(torch::equal(m->forward(in), y32));
  }
}

TEST(Bf16, EngineFp32UnchangedAndBf16Close) {
  Engine engine = Engine::load(tiny_model_path());
  const Timeline tl = parse_timelines(kTimelineText, "t.txt").at(0);
  GenerateOptions g;
  g.seed = 4;
  g.cleanup = false;
  const Motion a = engine.generate(tl, g);
  if (!core::cpu_has_bf16()) {
    EXPECT_EQ(engine.generate(tl, g).joints, a.joints);
    GTEST_SKIP() << "this CPU has no AVX512-BF16 or AMX-BF16: the bf16 half is skipped";
  }
  g.precision = Precision::kBf16;
  const Motion b = engine.generate(tl, g);
  g.precision = Precision::kFp32;
  const Motion c = engine.generate(tl, g);
  // fp32 after a bf16 request: the same bits as before it.
  EXPECT_EQ(c.joints, a.joints);
  EXPECT_EQ(c.poses, a.poses);
  // bf16: the same motion up to rounding (joints in m), not the same bits.
  ASSERT_EQ(b.joints.size(), a.joints.size());
  double diff = 0, norm = 0;
  for (size_t i = 0; i < a.joints.size(); ++i) {
    diff += (b.joints[i] - a.joints[i]) * (b.joints[i] - a.joints[i]);
    norm += a.joints[i] * a.joints[i];
  }
  const double rel = std::sqrt(diff / norm);
  std::printf("[ bf16    ] tiny model, 10 DDPM steps: joints relative difference %.2e\n", rel);
  EXPECT_LT(rel, kMaxRelError);
  EXPECT_NE(b.joints, a.joints);
}

TEST(Bf16, RefusedOnACpuWithoutBf16ByEveryDoor) {
  const ScopedEnv no_bf16("STMC_NO_BF16", "1");
  ASSERT_FALSE(core::cpu_has_bf16());
  Engine engine = Engine::load(tiny_model_path());
  GenerateOptions g;
  g.precision = Precision::kBf16;
  try {
    engine.validate(g);
    ADD_FAILURE() << "bf16 accepted with STMC_NO_BF16=1";
  } catch (const OptionError& e) {
    EXPECT_EQ(e.field(), "precision");
    EXPECT_EQ(e.reason(), kReason);
  }
  const Timeline tl = parse_timelines(kTimelineText, "t.txt").at(0);
  EXPECT_THROW(engine.generate(tl, g), OptionError);
  g.precision = Precision::kFp32;
  EXPECT_NO_THROW(engine.validate(g));

  // The API: 422 naming options.precision.
  server::JobQueue queue(
      [](const server::JobRequest&, const GenerateOptions&, std::vector<std::string>&)
          -> server::JobResult { throw_internal("a rejected request reached the worker"); },
      server::JobQueueLimits{2, 4});
  server::ApiConfig config;
  config.model_path = tiny_model_path();
  config.limits = engine.limits();
  const server::Api api(config, queue);
  const std::string timeline =
      R"({"tracks": [{"intervals": [{"text": "walk in a circle", "start": 0, "end": 2,
        "bodyparts": ["legs"]}]}]})";
  const server::ApiResponse r =
      api.handle({"POST",
                  "/api/jobs",
                  {},
                  "{\"timeline\": " + timeline + R"(, "options": {"precision": "bf16"}})"});
  EXPECT_EQ(r.status, 422) << r.body;
  EXPECT_EQ(nlohmann::json::parse(r.body).value("error", ""),
            std::string("options.precision: ") + kReason);
  queue.shutdown();

  // The CLI: exit 2, "--precision: ...", nothing written.
  if (test::stmc_binary().empty()) return;
  const std::string dir = test::temp_dir("bf16_cli");
  core::write_file_atomic(dir + "/t.txt", kTimelineText);
  const std::string out = dir + "/m.bvh";
  const std::string cmd = "STMC_NO_BF16=1 " + test::stmc_binary() + " generate " + dir +
                          "/t.txt -o " + out + " -q --model " + tiny_model_path() +
                          " --precision bf16 > " + dir + "/stdout.txt 2> " + dir + "/stderr.txt";
  const int rc = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 2);
  EXPECT_EQ(core::read_file(dir + "/stderr.txt"),
            std::string("error: --precision: ") + kReason + "\n");
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(Bf16, CliGeneratesInBf16) {
  STMC_SKIP_WITHOUT_STMC_BINARY();
  SKIP_WITHOUT_BF16();
  const std::string dir = test::temp_dir("bf16_cli_ok");
  core::write_file_atomic(dir + "/t.txt", kTimelineText);
  for (const char* p : {"fp32", "bf16"}) {
    const std::string out = dir + "/" + p + ".json";
    const std::string cmd = test::stmc_binary() + " generate " + dir + "/t.txt -o " + out +
                            " -q --model " + tiny_model_path() + " --precision " + p + " > " + dir +
                            "/stdout.txt 2> " + dir + "/stderr.txt";
    const int rc = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(rc));
    EXPECT_EQ(WEXITSTATUS(rc), 0) << core::read_file(dir + "/stderr.txt");
    EXPECT_TRUE(std::filesystem::exists(out)) << p;
  }
}
