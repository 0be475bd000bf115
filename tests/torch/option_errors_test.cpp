// One table of bad generation options through the three doors of the engine: the library
// (Engine::validate, generate), the command line (`stmc generate`) and the HTTP API (POST
// /api/jobs, POST /api/plan). Each must reject the option with the engine's reason, named the
// caller's way: the field for the library, the flag for the CLI, "options.<key>" for the API.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/file_util.h"
#include "server/api.h"
#include "server/job_queue.h"
#include "stmc/engine.h"
#include "stmc/error.h"
#include "test_support.h"
#include "tiny_model.h"

using namespace stmc;
using Json = nlohmann::json;

namespace {

const char* kTimelineText = "walk in a circle # 0 # 2 # legs\n";
const char* kTimelineJson =
    R"({"tracks": [{"intervals": [{"text": "walk in a circle", "start": 0, "end": 2,
        "bodyparts": ["legs"]}]}]})";

// 10 diffusion steps, DDPM by default (no sampling metadata).
std::string tiny_model_path() {
  static const std::string path = test::make_tiny_model({"", "walk in a circle"}, "option_errors");
  return path;
}

struct BadOption {
  const char* what;
  // The library's way to ask for it (the name parsers throw for unknown names).
  std::function<void(GenerateOptions&)> set;
  const char* cli;     // the flags
  const char* api;     // the "options" object
  const char* field;   // as the engine names it
  const char* reason;  // the same words from every door
};

const std::vector<BadOption>& bad_options() {
  static const std::vector<BadOption> rows = {
      {"guidance above the limit", [](GenerateOptions& g) { g.guidance = 60; }, "--guidance 60",
       R"({"guidance": 60})", "guidance", "60 is not in [0, 50]"},
      {"negative guidance", [](GenerateOptions& g) { g.guidance = -1; }, "--guidance -1",
       R"({"guidance": -1})", "guidance", "-1 is not in [0, 50]"},
      {"overlap above the limit", [](GenerateOptions& g) { g.overlap_s = 6; }, "--overlap 6",
       R"({"overlap": 6})", "overlap", "6 is not in [0, 5]"},
      {"negative overlap", [](GenerateOptions& g) { g.overlap_s = -0.5; }, "--overlap -0.5",
       R"({"overlap": -0.5})", "overlap", "-0.5 is not in [0, 5]"},
      {"DDIM steps beyond the model's",
       [](GenerateOptions& g) {
         g.sampler = SamplerKind::kDdim;
         g.steps = 11;
       },
       "--sampler ddim --steps 11", R"({"sampler": "ddim", "steps": 11})", "steps",
       "11 is not in 0..10 (the model's diffusion steps; 0 means all)"},
      {"negative steps",
       [](GenerateOptions& g) {
         g.sampler = SamplerKind::kDdim;
         g.steps = -2;
       },
       "--sampler ddim --steps -2", R"({"sampler": "ddim", "steps": -2})", "steps",
       "-2 is not in 0..10 (the model's diffusion steps; 0 means all)"},
      {"fewer steps with the model's DDPM", [](GenerateOptions& g) { g.steps = 4; }, "--steps 4",
       R"({"steps": 4})", "steps",
       "the ddpm sampler runs all 10 steps of the model; 4 steps need the ddim sampler"},
      {"hybrid switch at T",
       [](GenerateOptions& g) {
         g.sampler = SamplerKind::kHybrid;
         g.switch_t = 10;
       },
       "--sampler hybrid --switch-t 10", R"({"sampler": "hybrid", "switch_t": 10})", "switch_t",
       "10 is not in 1..9"},
      {"hybrid switch at 0",
       [](GenerateOptions& g) {
         g.sampler = SamplerKind::kHybrid;
         g.switch_t = 0;
       },
       "--sampler hybrid --switch-t 0", R"({"sampler": "hybrid", "switch_t": 0})", "switch_t",
       "0 is not in 1..9"},
      {"unknown mode", [](GenerateOptions& g) { g.mode = parse_generation_mode("fast"); },
       "--mode fast", R"({"mode": "fast"})", "mode",
       "unknown mode 'fast' (expected stmc, sinc, sinc-lerp, onetext or singletrack)"},
      {"unknown sampler", [](GenerateOptions& g) { g.sampler = parse_sampler_kind("euler"); },
       "--sampler euler", R"({"sampler": "euler"})", "sampler",
       "unknown sampler 'euler' (expected ddpm, ddim, ddpm-textbook or hybrid)"},
      {"unknown crop context", [](GenerateOptions& g) { g.context = parse_crop_context("mine"); },
       "--context mine", R"({"context": "mine"})", "context",
       "unknown crop context 'mine' (expected shared or own)"},
      {"unknown waypoint method",
       [](GenerateOptions& g) { g.waypoint_method = parse_waypoint_method("spline"); },
       "--waypoint-method spline", R"({"waypoint_method": "spline"})", "waypoint_method",
       "unknown waypoint method 'spline' (expected projection, gradient or reconstruction)"},
      {"unknown precision", [](GenerateOptions& g) { g.precision = parse_precision("fp16"); },
       "--precision fp16", R"({"precision": "fp16"})", "precision",
       "unknown precision 'fp16' (expected fp32 or bf16)"},
      {"edit margin above the limit", [](GenerateOptions& g) { g.edit_margin_s = 11; },
       "--edit-margin 11", R"({"edit_margin": 11})", "edit_margin", "11 is not in [0, 10]"},
  };
  return rows;
}

// The field and reason of the OptionError that f throws; "none" when it throws none.
std::pair<std::string, std::string> option_error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const OptionError& e) {
    EXPECT_EQ(std::string(e.what()), e.field() + ": " + e.reason());
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    return {e.field(), e.reason()};
  }
  return {"none", ""};
}

std::string cli_flag(const std::string& field) {
  std::string flag = "--" + field;
  for (char& c : flag)
    if (c == '_') c = '-';
  return flag;
}

}  // namespace

TEST(OptionErrors, EngineNamesTheFieldWithTheReason) {
  Engine engine = Engine::load(tiny_model_path());
  const Timeline tl = parse_timelines(kTimelineText, "t.txt").at(0);
  for (const BadOption& row : bad_options()) {
    SCOPED_TRACE(row.what);
    const auto [field, reason] = option_error_of([&] {
      GenerateOptions g;
      row.set(g);
      engine.validate(g);
    });
    EXPECT_EQ(field, row.field);
    EXPECT_EQ(reason, row.reason);
    // generate() and plan() stop at the same rule, before any denoising step.
    GenerateOptions g;
    try {
      row.set(g);
    } catch (const OptionError&) {
      continue;  // a name the parser refused: nothing to generate with
    }
    int steps = 0;
    g.progress = [&steps](int, int) { ++steps; };
    EXPECT_EQ(option_error_of([&] { engine.generate(tl, g); }), std::make_pair(field, reason));
    EXPECT_EQ(option_error_of([&] { engine.plan(tl, g); }), std::make_pair(field, reason));
    EXPECT_EQ(steps, 0);
  }
  // The rows' options are rejected by the rules, not by a broken set-up: the neighbours pass.
  GenerateOptions ok;
  ok.guidance = 50;
  ok.overlap_s = 5;
  ok.sampler = SamplerKind::kHybrid;
  ok.switch_t = 9;
  ok.edit_margin_s = 10;
  EXPECT_NO_THROW(engine.validate(ok));
  ok.sampler = SamplerKind::kDdim;
  ok.steps = 10;
  EXPECT_NO_THROW(engine.validate(ok));
}

TEST(OptionErrors, CliNamesTheFlagWithTheSameReason) {
  STMC_SKIP_WITHOUT_STMC_BINARY();
  const std::string dir = test::temp_dir("option_errors_cli");
  core::write_file_atomic(dir + "/t.txt", kTimelineText);
  for (const BadOption& row : bad_options()) {
    SCOPED_TRACE(row.what);
    const std::string out = dir + "/m.bvh";
    const std::string cmd = test::stmc_binary() + " generate " + dir + "/t.txt -o " + out +
                            " -q --model " + tiny_model_path() + " " + row.cli + " > " + dir +
                            "/stdout.txt 2> " + dir + "/stderr.txt";
    const int rc = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(rc));
    EXPECT_EQ(WEXITSTATUS(rc), 2);
    EXPECT_EQ(core::read_file(dir + "/stderr.txt"),
              "error: " + cli_flag(row.field) + ": " + row.reason + "\n");
    EXPECT_FALSE(std::filesystem::exists(out));
  }
}

TEST(OptionErrors, ApiNamesTheOptionsKeyWithTheSameReason) {
  Engine engine = Engine::load(tiny_model_path());
  server::JobQueue queue(
      [](const server::JobRequest&, const GenerateOptions&, std::vector<std::string>&)
          -> server::JobResult { throw_internal("a rejected request reached the worker"); },
      server::JobQueueLimits{2, 4});
  server::ApiConfig config;
  config.model_path = tiny_model_path();
  config.limits = engine.limits();
  const server::Api api(config, queue);
  for (const BadOption& row : bad_options()) {
    SCOPED_TRACE(row.what);
    const std::string key = std::string("options.") + row.field;
    const std::string options = row.api;
    for (const char* path : {"/api/jobs", "/api/plan"}) {
      const server::ApiResponse r = api.handle(
          {"POST",
           path,
           {},
           "{\"timeline\": " + std::string(kTimelineJson) + ", \"options\": " + options + "}"});
      EXPECT_EQ(r.status, 422) << path << " " << r.body;
      const Json j = Json::parse(r.body);
      EXPECT_EQ(j.value("error", ""), key + ": " + row.reason) << path;
      ASSERT_EQ(j["errors"].size(), 1u) << path << " " << r.body;
      EXPECT_EQ(j["errors"][0]["field"], key) << path;
    }
  }
  EXPECT_EQ(queue.counts().pending, 0);
  queue.shutdown();
}
