// The HTTP API over loopback (docs/api.md): the real HttpServer on an ephemeral port with a tiny
// random model, driven by cpp-httplib's client. Good and bad requests, every error status, cancel,
// concurrent clients, the static files, and that each result format parses.
#include <gtest/gtest.h>
#include <httplib.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "io/npz.h"
#include "model/mdm_denoiser.h"
#include "model/model_file.h"
#include "server/api.h"
#include "server/generation_job.h"
#include "server/http_server.h"
#include "server/job_queue.h"
#include "stmc/body_part_autofill.h"
#include "stmc/engine.h"
#include "stmc/error.h"
#include "test_support.h"

using namespace stmc;
using Json = nlohmann::json;

namespace {

const char* kTimelineJson = R"({"tracks": [
  {"intervals": [{"text": "walk in a circle", "start": 0, "end": 3, "bodyparts": ["legs"]}]},
  {"intervals": [{"text": "wave the right hand", "start": 1, "end": 2, "bodyparts": ["right arm"]}]}
]})";

// A tiny model (latent 32, 10 diffusion steps) with an embedded table of the texts it needs, as
// tests/torch/engine_test.cpp makes it.
std::string tiny_model_path() {
  static const std::string path = [] {
    model::MdmConfig c;
    c.latent_dim = 32, c.num_layers = 1, c.num_heads = 4, c.ff_size = 48, c.n_text_tokens = 1;
    auto m = model::MdmModel::random(c, 3);
    model::ModelFile f = m->to_model_file();
    f.diffusion.timesteps = 10;
    const std::vector<std::string> texts = {"", "walk in a circle", "wave the right hand",
                                            "walk in a circle while wave the right hand",
                                            "walk in a circle and then wave the right hand"};
    std::vector<float> emb;
    for (size_t i = 0; i < texts.size(); ++i) {
      for (int d = 0; d < c.tx_dim; ++d) emb.push_back(std::sin(0.1f * d + i));
    }
    f.text_table = model::TextTable(texts, emb, 1, c.tx_dim, {}, "tiny");
    const std::string p = test::temp_dir("server_model") + "/tiny.stmc.safetensors";
    f.save(p);
    return p;
  }();
  return path;
}

// The server in-process: Engine, queue, Api and HttpServer on 127.0.0.1:<any>. While `hold` is
// set the worker waits before each job, so tests can see queued/running states and fill the
// queue deterministically.
class ServerFixture : public ::testing::Test {
 protected:
  void SetUp() override {
    engine_ = std::make_unique<Engine>(Engine::load(tiny_model_path()));
    autofill_ = std::make_unique<BodyPartAutofill>(
        BodyPartAutofill::load(test::source_dir() + "/models/bodyparts.safetensors"));
    queue_ = std::make_unique<server::JobQueue>(
        [this](const server::JobRequest& job, const GenerateOptions& o, std::vector<std::string>&) {
          {
            std::unique_lock<std::mutex> l(mu_);
            ++started_;
            cv_.notify_all();
            while (hold_) {
              if (o.cancel->load()) throw Error(ErrorCode::kCancelled, "cancelled");
              cv_.wait_for(l, std::chrono::milliseconds(2));
            }
          }
          return server::run_generation_job(*engine_, job, o);
        },
        server::JobQueueLimits{3, 32});
    server::ApiConfig config;
    config.model_path = tiny_model_path();
    config.limits = engine_->limits();
    config.max_body_bytes = 64 * 1024;
    config.autofill = autofill_.get();
    config.text_warnings = [this](const Timeline& tl) { return engine_->text_warnings(tl); };
    api_ = std::make_unique<server::Api>(config, *queue_);
    web_ = test::temp_dir("server_web");
    std::ofstream(web_ + "/index.html") << "<!doctype html><title>editor</title>\n";
    std::filesystem::create_directories(web_ + "/node_modules/three/build");
    std::ofstream(web_ + "/node_modules/three/build/three.module.js")
        << "export const REVISION='x';\n";
    server::HttpServerOptions ho;
    ho.port = 0;
    ho.web_root = web_;
    http_ = std::make_unique<server::HttpServer>(*api_, ho);
    port_ = http_->bind();
    thread_ = std::thread([this] { http_->run(); });
    // run() starts listening on its thread: wait until it answers.
    for (int i = 0; i < 500; ++i) {
      if (client().Get("/api/health")) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }

  void TearDown() override {
    release();
    http_->stop();
    thread_.join();
    queue_->shutdown();
  }

  httplib::Client client() const {
    httplib::Client c("127.0.0.1", port_);
    c.set_read_timeout(20, 0);
    return c;
  }

  void hold() {
    std::lock_guard<std::mutex> l(mu_);
    hold_ = true;
  }
  void release() {
    std::lock_guard<std::mutex> l(mu_);
    hold_ = false;
    cv_.notify_all();
  }
  // Waits until the worker has picked up `n` jobs in all.
  void wait_started(int n) {
    std::unique_lock<std::mutex> l(mu_);
    ASSERT_TRUE(cv_.wait_for(l, std::chrono::seconds(10), [&] { return started_ >= n; }));
  }

  static Json body_json(const httplib::Result& r) {
    EXPECT_TRUE(r);
    if (!r) return Json();
    EXPECT_NE(r->get_header_value("Content-Type").find("application/json"), std::string::npos)
        << r->body;
    return Json::parse(r->body);
  }

  std::string submit(const std::string& timeline, const std::string& options = "{}") {
    auto r =
        client().Post("/api/jobs", "{\"timeline\": " + timeline + ", \"options\": " + options + "}",
                      "application/json");
    EXPECT_TRUE(r);
    if (!r) return "";
    EXPECT_EQ(r->status, 202) << r->body;
    const Json j = Json::parse(r->body);
    EXPECT_EQ(j["status"], "queued");
    EXPECT_EQ(r->get_header_value("Location"), "/api/jobs/" + j["id"].get<std::string>());
    return j["id"];
  }

  Json wait_done(const std::string& id) {
    Json j;
    for (int i = 0; i < 2000; ++i) {
      auto r = client().Get(("/api/jobs/" + id).c_str());
      EXPECT_TRUE(r);
      if (!r) return j;
      EXPECT_EQ(r->status, 200);
      j = Json::parse(r->body);
      const std::string s = j["status"];
      if (s != "queued" && s != "running") return j;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ADD_FAILURE() << "job " << id << " did not finish";
    return j;
  }

  std::unique_ptr<Engine> engine_;
  std::unique_ptr<BodyPartAutofill> autofill_;
  std::unique_ptr<server::JobQueue> queue_;
  std::unique_ptr<server::Api> api_;
  std::unique_ptr<server::HttpServer> http_;
  std::thread thread_;
  std::string web_;
  int port_ = 0;
  std::mutex mu_;
  std::condition_variable cv_;
  bool hold_ = false;
  int started_ = 0;
};

uint32_t le32(const std::string& s, size_t at) {
  uint32_t v = 0;
  std::memcpy(&v, s.data() + at, 4);
  return v;
}

}  // namespace

TEST_F(ServerFixture, Health) {
  auto r = client().Get("/api/health");
  const Json j = body_json(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["model"]["timesteps"], 10);
  EXPECT_EQ(j["model"]["fps"], 20.0);
  EXPECT_EQ(j["model"]["guidance"], 2.5);  // the tiny model's file names none
  EXPECT_EQ(j["queue"]["capacity"], 3);
  EXPECT_EQ(j["queue"]["pending"], 0);
  EXPECT_EQ(j["limits"]["max_body_bytes"], 64 * 1024);
  EXPECT_EQ(j["limits"]["max_duration_s"], kMaxTimelineSeconds);
  EXPECT_EQ(j["limits"]["max_prompts"], kMaxPromptsPerTimeline);
}

TEST_F(ServerFixture, ParseAndFormatTimelineText) {
  const std::string text =
      "walk in a circle # 0.0 # 3.0 # legs\nwave the right hand # 1.0 # 2.0 # right arm\n";
  auto r = client().Post("/api/timeline/parse", text, "text/plain");
  Json j = body_json(r);
  ASSERT_EQ(r->status, 200) << r->body;
  ASSERT_EQ(j["timeline"]["tracks"].size(), 2u);  // the greedy track assignment
  EXPECT_EQ(j["timeline"]["tracks"][1]["intervals"][0]["text"], "wave the right hand");
  EXPECT_EQ(j["problems"].size(), 0u);
  // Back to text: the same lines.
  r = client().Post("/api/timeline/format", j["timeline"].dump(), "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->body, text + "\n");
  // Syntax error: 422 with the line and the field.
  r = client().Post("/api/timeline/parse", "walk # 0 # 3 # legs\nwave # 1 # 2 # Left Arm\n",
                    "text/plain");
  j = body_json(r);
  EXPECT_EQ(r->status, 422);
  ASSERT_EQ(j["errors"].size(), 1u);
  EXPECT_EQ(j["errors"][0]["line"], 2);
  EXPECT_EQ(j["errors"][0]["field"], "bodyparts");
  // A semantic problem (start after end) still parses, and is listed.
  r = client().Post("/api/timeline/parse", "walk # 5 # 3 # legs\n", "text/plain");
  j = body_json(r);
  EXPECT_EQ(r->status, 200);
  ASSERT_EQ(j["problems"].size(), 1u);
  EXPECT_EQ(j["problems"][0]["line"], 1);
}

TEST_F(ServerFixture, PlanGoodAndBad) {
  auto r = client().Post("/api/plan",
                         std::string("{\"timeline\": ") + kTimelineJson + ", \"overlap\": 0.5}",
                         "application/json");
  Json j = body_json(r);
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(j["plan"]["max_t"], 60);
  EXPECT_EQ(j["plan"]["overlap_frames"], 10);
  const Json& texts = j["plan"]["texts"];
  EXPECT_NE(std::find(texts.begin(), texts.end(), "walk in a circle"), texts.end()) << texts;
  EXPECT_NE(std::find(texts.begin(), texts.end(), "wave the right hand"), texts.end()) << texts;
  EXPECT_EQ(j["bodyparts"].size(), 0u);
  // An interval whose end is before its start: the interval and the field.
  const std::string bad = R"({"timeline": {"tracks": [
    {"intervals": [{"text": "walk in a circle", "start": 0, "end": 3, "bodyparts": ["legs"]}]},
    {"intervals": [{"text": "wave the right hand", "start": 2, "end": 1, "bodyparts": ["right arm"]}]}]}})";
  r = client().Post("/api/plan", bad, "application/json");
  j = body_json(r);
  EXPECT_EQ(r->status, 422);
  ASSERT_EQ(j["errors"].size(), 1u);
  EXPECT_EQ(j["errors"][0]["track"], 1);
  EXPECT_EQ(j["errors"][0]["interval"], 0);
  EXPECT_EQ(j["errors"][0]["field"], "start");
  EXPECT_NE(j["error"].get<std::string>().find("tracks[1].intervals[0]"), std::string::npos);
  // A typo'd key, a wrong type, an unknown body part.
  r = client().Post(
      "/api/plan",
      R"({"timeline": {"tracks": [{"intervals": [{"txt": "a", "start": 0, "end": 1}]}]}})",
      "application/json");
  j = body_json(r);
  EXPECT_EQ(r->status, 422);
  EXPECT_EQ(j["errors"][0]["interval"], 0);
  r = client().Post(
      "/api/plan",
      R"({"timeline": {"tracks": [{"intervals": [{"text": "a", "start": 0, "end": 1, "bodyparts": ["tail"]}]}]}})",
      "application/json");
  j = body_json(r);
  EXPECT_EQ(r->status, 422);
  EXPECT_EQ(j["errors"][0]["field"], "bodyparts");
  r = client().Post("/api/plan", "{\"mode\": \"stmc\"}", "application/json");
  EXPECT_EQ(body_json(r)["errors"][0]["field"], "timeline");
  EXPECT_EQ(r->status, 422);
  // Too long and too many prompts: the timeline module's limits.
  r = client().Post(
      "/api/plan",
      R"({"timeline": {"tracks": [{"intervals": [{"text": "walk in a circle", "start": 0, "end": 601, "bodyparts": ["legs"]}]}]}})",
      "application/json");
  EXPECT_EQ(r->status, 422);
  EXPECT_NE(body_json(r)["error"].get<std::string>().find("600"), std::string::npos);
  Json many = {{"tracks", Json::array({{{"intervals", Json::array()}}})}};
  for (int i = 0; i <= kMaxPromptsPerTimeline; ++i)
    many["tracks"][0]["intervals"].push_back(
        {{"text", "walk in a circle"}, {"start", i}, {"end", i + 1}, {"bodyparts", {"legs"}}});
  r = client().Post("/api/plan", Json({{"timeline", many}}).dump(), "application/json");
  EXPECT_EQ(r->status, 422);
}

TEST_F(ServerFixture, PlanFillsMissingBodyParts) {
  auto r = client().Post(
      "/api/plan",
      R"({"timeline": {"tracks": [{"intervals": [{"text": "walk in a circle", "start": 0, "end": 3}]}]}})",
      "application/json");
  const Json j = body_json(r);
  ASSERT_EQ(r->status, 200) << r->body;
  ASSERT_EQ(j["bodyparts"].size(), 1u);
  EXPECT_EQ(j["bodyparts"][0]["track"], 0);
  EXPECT_EQ(j["bodyparts"][0]["interval"], 0);
  EXPECT_FALSE(j["bodyparts"][0]["bodyparts"].empty());
  EXPECT_NE(j["bodyparts"][0]["note"].get<std::string>().find("walk in a circle"),
            std::string::npos);
  EXPECT_EQ(j["timeline"]["tracks"][0]["intervals"][0]["bodyparts"],
            j["bodyparts"][0]["bodyparts"]);
}

TEST_F(ServerFixture, JobRunsAndEveryResultFormatParses) {
  const std::string id = submit(kTimelineJson, R"({"seed": 3, "sampler": "ddim", "steps": 5})");
  const Json s = wait_done(id);
  ASSERT_EQ(s["status"], "done") << s.dump();
  EXPECT_EQ(s["frames"], 60);
  EXPECT_EQ(s["fps"], 20.0);
  EXPECT_EQ(s["progress"]["step"], 5);
  EXPECT_EQ(s["progress"]["total"], 5);

  auto r = client().Get(("/api/jobs/" + id + "/result?format=json").c_str());
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Disposition"), "attachment; filename=motion.json");
  const Json motion = Json::parse(r->body);
  EXPECT_EQ(motion["format"], "stmc-motion");
  EXPECT_EQ(motion["n_frames"], 60);
  EXPECT_EQ(motion["joints"].size(), 60u);
  EXPECT_EQ(motion["joints"][0].size(), 24u);
  EXPECT_EQ(motion["rotations"][0].size(), 22u);

  r = client().Get(("/api/jobs/" + id + "/result?format=bvh").c_str());
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  EXPECT_EQ(r->body.rfind("HIERARCHY", 0), 0u);
  EXPECT_NE(r->body.find("Frames: 60"), std::string::npos);

  r = client().Get(("/api/jobs/" + id + "/result?format=glb").c_str());
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "model/gltf-binary");
  ASSERT_GE(r->body.size(), 20u);
  EXPECT_EQ(r->body.substr(0, 4), "glTF");
  EXPECT_EQ(le32(r->body, 4), 2u);              // glTF 2.0
  EXPECT_EQ(le32(r->body, 8), r->body.size());  // total length
  EXPECT_EQ(r->body.substr(16, 4), "JSON");     // first chunk
  const Json gltf = Json::parse(r->body.substr(20, le32(r->body, 12)));
  EXPECT_EQ(gltf["asset"]["version"], "2.0");
  EXPECT_FALSE(gltf["animations"].empty());

  r = client().Get(("/api/jobs/" + id + "/result?format=npz").c_str());
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  EXPECT_EQ(r->body.substr(0, 2), "PK");  // a zip archive

  // The same seed and options give the same motion (the worker reuses the engine).
  const std::string id2 = submit(kTimelineJson, R"({"seed": 3, "sampler": "ddim", "steps": 5})");
  ASSERT_EQ(wait_done(id2)["status"], "done");
  auto r2 = client().Get(("/api/jobs/" + id2 + "/result").c_str());  // json by default
  ASSERT_TRUE(r2);
  EXPECT_EQ(Json::parse(r2->body), motion);

  r = client().Get(("/api/jobs/" + id + "/result?format=fbx").c_str());
  EXPECT_EQ(r->status, 400);
}

TEST_F(ServerFixture, JobStatusCarriesDiagnosticsAndCleanupCanBeTurnedOff) {
  const std::string id = submit(kTimelineJson, R"({"seed": 1, "sampler": "ddim", "steps": 3})");
  const Json s = wait_done(id);
  ASSERT_EQ(s["status"], "done") << s.dump();
  const Json& d = s["diagnostics"];
  ASSERT_TRUE(d.is_object()) << s.dump();
  for (const char* k : {"foot_skating_cm_s", "floor_penetration_cm", "floating_cm",
                        "bone_length_variation_cm", "seams", "prompts", "cleanup"})
    EXPECT_TRUE(d.contains(k)) << k << " missing: " << d.dump();
  EXPECT_TRUE(d["cleanup"]["one_skeleton"].get<bool>());
  EXPECT_TRUE(d["cleanup"]["feet"].get<bool>());
  EXPECT_TRUE(d["cleanup"]["contact_spans"].is_array());
  EXPECT_EQ(d["prompts"].size(), 2u);
  EXPECT_EQ(d["seams"].size(), 2u) << d["seams"].dump();  // the boundaries at 1 s and 2 s

  const std::string raw =
      submit(kTimelineJson, R"({"seed": 1, "sampler": "ddim", "steps": 3, "cleanup": false})");
  const Json r = wait_done(raw);
  ASSERT_EQ(r["status"], "done") << r.dump();
  EXPECT_TRUE(r["diagnostics"]["cleanup"].is_null());
  auto a = client().Get(("/api/jobs/" + id + "/result").c_str());
  auto b = client().Get(("/api/jobs/" + raw + "/result").c_str());
  ASSERT_TRUE(a && b);
  EXPECT_NE(Json::parse(a->body)["joints"], Json::parse(b->body)["joints"]);

  auto bad = client().Post(
      "/api/jobs",
      std::string("{\"timeline\": ") + kTimelineJson + ", \"options\": {\"cleanup\": \"yes\"}}",
      "application/json");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 422) << bad->body;
  EXPECT_NE(bad->body.find("cleanup"), std::string::npos) << bad->body;
}

TEST_F(ServerFixture, ErrorStatuses) {
  // 404: unknown job, unknown endpoint, missing static file.
  auto r = client().Get("/api/jobs/0123456789abcdef");
  EXPECT_EQ(r->status, 404);
  EXPECT_TRUE(body_json(r).contains("error"));
  EXPECT_EQ(client().Get("/api/jobs/0123456789abcdef/result")->status, 404);
  EXPECT_EQ(client().Post("/api/jobs/0123456789abcdef/cancel", "", "text/plain")->status, 404);
  r = client().Get("/api/nothing");
  EXPECT_EQ(r->status, 404);
  EXPECT_TRUE(body_json(r).contains("error"));
  r = client().Get("/missing.js");
  EXPECT_EQ(r->status, 404);
  // 405: a known path with the wrong method.
  r = client().Get("/api/plan");
  EXPECT_EQ(r->status, 405);
  EXPECT_TRUE(body_json(r).contains("error"));
  // 400: not JSON.
  r = client().Post("/api/jobs", "{\"timeline\": ", "application/json");
  EXPECT_EQ(r->status, 400);
  EXPECT_TRUE(body_json(r).contains("error"));
  // 413: larger than max_body_bytes (httplib's own check, with our JSON body).
  r = client().Post("/api/plan", std::string(70 * 1024, ' '), "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 413);
  EXPECT_TRUE(body_json(r).contains("error"));
  // 422: bad options are rejected before queuing.
  r = client().Post(
      "/api/jobs", std::string("{\"timeline\": ") + kTimelineJson + R"(, "options": {"steps": 4}})",
      "application/json");
  EXPECT_EQ(r->status, 422);
  EXPECT_EQ(body_json(r)["errors"][0]["field"], "options.steps");
  EXPECT_EQ(queue_->counts().pending + queue_->counts().running + queue_->counts().finished, 0);
}

TEST_F(ServerFixture, ConflictWhileRunningQueueFullAndCancel) {
  hold();
  const std::string running = submit(kTimelineJson);
  wait_started(1);
  // 409: no result yet.
  auto r = client().Get(("/api/jobs/" + running + "/result?format=glb").c_str());
  EXPECT_EQ(r->status, 409);
  EXPECT_EQ(body_json(r)["status"], "running");
  // Fill the queue (capacity 3), then 503.
  std::vector<std::string> queued;
  for (int i = 0; i < 3; ++i) queued.push_back(submit(kTimelineJson));
  r = client().Post("/api/jobs", std::string("{\"timeline\": ") + kTimelineJson + "}",
                    "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 503);
  EXPECT_EQ(body_json(r)["error"].get<std::string>().rfind("queue full", 0), 0u);
  EXPECT_EQ(body_json(client().Get("/api/health"))["queue"]["pending"], 3);
  // Cancel a queued job (POST .../cancel) and one with DELETE: they never run.
  r = client().Post(("/api/jobs/" + queued[0] + "/cancel").c_str(), "", "text/plain");
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(body_json(r)["status"], "cancelled");
  r = client().Delete(("/api/jobs/" + queued[1]).c_str());
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(body_json(r)["status"], "cancelled");
  EXPECT_EQ(client().Get(("/api/jobs/" + queued[0] + "/result").c_str())->status, 409);
  // Cancel the running one: it stops.
  r = client().Post(("/api/jobs/" + running + "/cancel").c_str(), "", "text/plain");
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(wait_done(running)["status"], "cancelled");
  release();
  EXPECT_EQ(wait_done(queued[2])["status"], "done");
  EXPECT_EQ(wait_done(queued[0])["status"], "cancelled");
  std::lock_guard<std::mutex> l(mu_);
  EXPECT_EQ(started_, 2) << "cancelled queued jobs must never start";
}

TEST_F(ServerFixture, ConcurrentClientsSubmitAtOnce) {
  // 3 clients at a time (the queue's capacity) submit, poll and fetch in parallel, twice over.
  for (int round = 0; round < 2; ++round) {
    hold();
    std::vector<std::string> ids(3);
    std::vector<std::thread> threads;
    for (int i = 0; i < 3; ++i) {
      threads.emplace_back([&, i] {
        auto r = client().Post("/api/jobs",
                               std::string("{\"timeline\": ") + kTimelineJson +
                                   ", \"options\": {\"seed\": " + std::to_string(i) + "}}",
                               "application/json");
        if (r && r->status == 202) ids[i] = Json::parse(r->body)["id"];
      });
    }
    for (auto& t : threads) t.join();
    threads.clear();
    release();
    std::atomic<int> ok{0};
    for (int i = 0; i < 3; ++i) {
      ASSERT_FALSE(ids[i].empty()) << "client " << i << " was refused";
      threads.emplace_back([&, i] {
        for (int k = 0; k < 4000; ++k) {
          auto r = client().Get(("/api/jobs/" + ids[i] + "/result?format=bvh").c_str());
          if (r && r->status == 200 && r->body.rfind("HIERARCHY", 0) == 0) {
            ++ok;
            return;
          }
          if (!r || r->status != 409) return;
          std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
      });
    }
    for (auto& t : threads) t.join();
    EXPECT_EQ(ok.load(), 3);
    EXPECT_NE(ids[0], ids[1]);
    EXPECT_NE(ids[1], ids[2]);
  }
}

TEST_F(ServerFixture, StaticFiles) {
  auto r = client().Get("/");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_NE(r->body.find("<title>editor</title>"), std::string::npos);
  r = client().Get("/vendor/three/build/three.module.js");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_NE(r->get_header_value("Content-Type").find("javascript"), std::string::npos);
  EXPECT_EQ(client().Get("/../index.html")->status, 404);
}

// `stmc serve` itself: prints the URL it listens on, answers, and stops cleanly (exit 0) on
// SIGTERM and on SIGINT.
TEST(ServeCommand, PrintsUrlAndStopsOnSignals) {
  for (const int sig : {SIGTERM, SIGINT}) {
    int out[2];
    ASSERT_EQ(pipe(out), 0);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, out[1], 1);
    posix_spawn_file_actions_addclose(&actions, out[0]);
    const std::string bin = test::stmc_binary(), model = tiny_model_path();
    std::vector<std::string> args = {bin,       "serve", "--port", "0",
                                     "--model", model,   "--web",  test::temp_dir("serve_cli_web")};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    ASSERT_EQ(posix_spawn(&pid, bin.c_str(), &actions, nullptr, argv.data(), environ), 0);
    posix_spawn_file_actions_destroy(&actions);
    close(out[1]);
    // The first line names the URL; read until it comes (30 s at most).
    std::string text;
    const std::regex url(R"(listening on http://127\.0\.0\.1:(\d+)/)");
    std::smatch m;
    for (int i = 0; i < 300 && !std::regex_search(text, m, url); ++i) {
      pollfd p{out[0], POLLIN, 0};
      if (poll(&p, 1, 100) > 0) {
        char buf[512];
        const ssize_t n = read(out[0], buf, sizeof buf);
        if (n <= 0) break;
        text.append(buf, static_cast<size_t>(n));
      }
    }
    ASSERT_TRUE(std::regex_search(text, m, url)) << text;
    httplib::Client c("127.0.0.1", std::stoi(m[1].str()));
    auto r = c.Get("/api/health");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200);
    EXPECT_EQ(Json::parse(r->body)["model"]["path"], model);
    r = c.Get("/");  // no index.html in the web folder: the placeholder page
    ASSERT_TRUE(r);
    EXPECT_NE(r->body.find("/api/health"), std::string::npos);
    kill(pid, sig);
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(WIFEXITED(status)) << "killed by signal " << sig;
    if (WIFEXITED(status)) {
      EXPECT_EQ(WEXITSTATUS(status), 0);
    }
    char buf[512];
    ssize_t n;
    while ((n = read(out[0], buf, sizeof buf)) > 0) text.append(buf, static_cast<size_t>(n));
    close(out[0]);
    EXPECT_NE(text.find("stmc serve: stopped"), std::string::npos) << text;
  }
}

// options.base_job + options.regenerate (docs/api.md): the finished job's motion is kept
// outside the windows, frame for frame, in the motion JSON and in the BVH (written on the base's
// bones); bad edits are refused at submission, naming the option.
// POST /api/export: a client's copy of a result (its motion JSON) gives the same files as the
// job's result, byte for byte, once the server no longer has the job; bad bodies are refused.
TEST_F(ServerFixture, ExportWritesTheFilesOfAMotionJsonTheClientHolds) {
  const std::string timeline = R"({"tracks": [{"intervals": [
    {"text": "walk in a circle", "start": 0, "end": 1.5, "bodyparts": ["legs"]}]}]})";
  const std::string id = submit(timeline, R"({"sampler": "ddim", "steps": 3, "seed": 7})");
  ASSERT_EQ(wait_done(id)["status"], "done");
  const auto result = [&](const char* format) {
    auto r = client().Get(("/api/jobs/" + id + "/result?format=" + format).c_str());
    EXPECT_TRUE(r && r->status == 200);
    return r ? r->body : std::string();
  };
  // Re-dumped compactly (round-trip doubles), as a browser's JSON.stringify would send it.
  const std::string motion = Json::parse(result("json")).dump();
  ASSERT_LT(motion.size(), 64u * 1024) << "the fixture's body limit";
  // The motion JSON's quaternions and joints have 6 decimals, so the files match the job's to
  // that rounding: BVH numbers within 1e-3 (degrees, cm), GLB and npz in size and kind.
  for (const char* format : {"bvh", "glb", "npz"}) {
    auto r = client().Post((std::string("/api/export?format=") + format).c_str(), motion,
                           "application/json");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << format << ": " << r->body;
    EXPECT_EQ(r->get_header_value("Content-Disposition"),
              std::string("attachment; filename=motion.") + format);
    const std::string want = result(format);
    if (std::string(format) == "glb") {
      // The JSON chunk's accessor min/max are text; the BIN chunk has the same length.
      const auto bin_length = [](const std::string& glb) {
        uint32_t json_len = 0, bin_len = 0;
        if (glb.size() < 28) return uint32_t(0);
        std::memcpy(&json_len, glb.data() + 12, 4);
        if (glb.size() < 28 + size_t(json_len)) return uint32_t(0);
        std::memcpy(&bin_len, glb.data() + 20 + json_len, 4);
        return bin_len;
      };
      EXPECT_EQ(r->body.substr(0, 4), "glTF");
      EXPECT_GT(bin_length(want), 0u);
      EXPECT_EQ(bin_length(r->body), bin_length(want));
      continue;
    }
    if (std::string(format) == "npz") {  // deflated: the same members, shapes and dtypes
      const io::Npz got = io::Npz::parse(r->body), exp = io::Npz::parse(want);
      ASSERT_EQ(got.names(), exp.names());
      for (const auto& name : exp.names()) {
        const io::NpyArray &x = got.get(name), &y = exp.get(name);
        EXPECT_EQ(x.is_text, y.is_text) << name;
        EXPECT_EQ(x.tensor.shape, y.tensor.shape) << name;
        if (x.is_text || y.is_text) {
          EXPECT_EQ(x.text, y.text) << name;
          continue;
        }
        const std::vector<double> xv = x.tensor.to_f64(), yv = y.tensor.to_f64();
        double worst = 0;
        for (size_t i = 0; i < std::min(xv.size(), yv.size()); ++i)
          worst = std::max(worst, std::abs(xv[i] - yv[i]));
        EXPECT_LT(worst, 1e-4) << name;
      }
      continue;
    }
    std::istringstream got(r->body), exp(want);
    std::string g, e;
    int numbers = 0;
    while (exp >> e) {
      ASSERT_TRUE(got >> g) << "the exported BVH is shorter";
      char* end = nullptr;
      const double ev = std::strtod(e.c_str(), &end);
      if (end != e.c_str() && *end == '\0') {
        EXPECT_NEAR(std::strtod(g.c_str(), nullptr), ev, 1e-3) << "BVH token " << numbers;
        ++numbers;
      } else {
        EXPECT_EQ(g, e);
      }
    }
    EXPECT_FALSE(got >> g) << "the exported BVH is longer";
    EXPECT_GT(numbers, 30 * 66);
  }
  // JSON (the default format) again: a quaternion that goes through the axis-angle poses may
  // come back 1e-6 off; every other field is the same.
  auto r = client().Post("/api/export", motion, "application/json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/json");
  Json a = Json::parse(motion), b = Json::parse(r->body);
  for (size_t t = 0; t < a["rotations"].size(); ++t)
    for (size_t k = 0; k < a["rotations"][t].size(); ++k)
      for (int c = 0; c < 4; ++c)
        EXPECT_NEAR(a["rotations"][t][k][c].get<double>(), b["rotations"][t][k][c].get<double>(),
                    1.5e-6)
            << "frame " << t << " joint " << k;
  a.erase("rotations");
  b.erase("rotations");
  EXPECT_EQ(a, b);
  // Refused: an unknown format, an empty body, a broken motion (naming the field), a GET.
  r = client().Post("/api/export?format=fbx", motion, "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  EXPECT_NE(body_json(r)["error"].get<std::string>().find("fbx"), std::string::npos);
  r = client().Post("/api/export?format=bvh", "", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  Json broken = Json::parse(motion);
  broken["joints"][3] = {1, 2};
  r = client().Post("/api/export?format=bvh", broken.dump(), "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 422);
  const std::string msg = body_json(r)["error"].get<std::string>();
  EXPECT_NE(msg.find("joints[3]"), std::string::npos) << msg;
  r = client().Get("/api/export?format=bvh");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 405);
}

TEST_F(ServerFixture, EditRegeneratesAWindowOfAFinishedJob) {
  const std::string opts = R"({"sampler": "ddim", "steps": 5, "seed": )";
  const std::string base = submit(kTimelineJson, opts + "3}");
  ASSERT_EQ(wait_done(base)["status"], "done");
  const std::string edit =
      submit(kTimelineJson, opts + R"(4, "base_job": ")" + base + R"(", "regenerate": [[1, 2]]})");
  const Json s = wait_done(edit);
  ASSERT_EQ(s["status"], "done") << s.dump();
  const auto get = [&](const std::string& id, const char* format) {
    auto r = client().Get(("/api/jobs/" + id + "/result?format=" + format).c_str());
    EXPECT_TRUE(r);
    EXPECT_EQ(r->status, 200);
    return r ? r->body : std::string();
  };
  const Json a = Json::parse(get(base, "json"));
  const Json b = Json::parse(get(edit, "json"));
  ASSERT_EQ(a["n_frames"], 60);
  ASSERT_EQ(b["n_frames"], 60);
  int changed = 0;
  for (int t = 0; t < 60; ++t) {
    const bool kept = t < 20 || t >= 40;  // [1, 2) s at 20 fps is regenerated
    if (kept) {
      EXPECT_EQ(a["rotations"][t], b["rotations"][t]) << "frame " << t;
      EXPECT_EQ(a["joints"][t], b["joints"][t]) << "frame " << t;
    } else {
      changed += a["rotations"][t] != b["rotations"][t];
    }
  }
  EXPECT_GT(changed, 10);  // another seed inside the window
  // The BVH frame lines of the kept frames are the base's, byte for byte.
  const auto frame_lines = [](const std::string& bvh) {
    std::vector<std::string> lines;
    std::istringstream in(bvh.substr(bvh.find("Frame Time:")));
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) lines.push_back(line);
    return lines;
  };
  const auto la = frame_lines(get(base, "bvh"));
  const auto lb = frame_lines(get(edit, "bvh"));
  ASSERT_EQ(la.size(), 60u);
  ASSERT_EQ(lb.size(), 60u);
  for (int t : {0, 10, 19, 40, 59}) EXPECT_EQ(la[t], lb[t]) << "BVH frame " << t;

  // Bad edits: 422 naming the option, nothing queued.
  const auto field_of = [&](const std::string& options) {
    auto r = client().Post(
        "/api/jobs",
        std::string("{\"timeline\": ") + kTimelineJson + ", \"options\": " + options + "}",
        "application/json");
    EXPECT_TRUE(r);
    if (!r) return std::string();
    EXPECT_EQ(r->status, 422) << options << " -> " << r->body;
    const Json j = Json::parse(r->body);
    return j["errors"].empty() ? std::string("?") : j["errors"][0]["field"].get<std::string>();
  };
  EXPECT_EQ(field_of(R"({"regenerate": "1-2"})"), "options.regenerate");
  EXPECT_EQ(field_of(R"({"base_job": "nope", "regenerate": "1-2"})"), "options.base_job");
  EXPECT_EQ(field_of(R"({"base_job": 7})"), "options.base_job");
  EXPECT_EQ(field_of(R"({"base_job": ")" + base + R"(", "regenerate": "2-1"})"),
            "options.regenerate");
  EXPECT_EQ(field_of(R"({"base_job": ")" + base + R"(", "regenerate": [[1, 2], "x"]})"),
            "options.regenerate[1]");
  EXPECT_EQ(field_of(R"({"base_job": ")" + base + R"(", "regenerate": "9-10"})"),
            "options.regenerate");  // outside the 3 s timeline
  EXPECT_EQ(field_of(R"({"base_job": ")" + base + R"("})"), "options.regenerate");  // nothing
  EXPECT_EQ(field_of(R"({"base_job": ")" + base + R"(", "regenerate": "1-2", "edit_margin": 11})"),
            "options.edit_margin");
  // A waypoint too far to reach is refused at submission, not by the worker.
  {
    auto r = client().Post(
        "/api/jobs",
        R"({"timeline": {"tracks": [{"intervals": [{"text": "walk in a circle", "start": 0,
            "end": 3, "bodyparts": ["legs"]}]}], "constraints": {"waypoints": [{"time": 0.5,
            "x": 30, "y": 0}]}}})",
        "application/json");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 422) << r->body;
    EXPECT_NE(r->body.find("m/s is allowed"), std::string::npos) << r->body;
    EXPECT_NE(r->body.find("waypoints[0]"), std::string::npos) << r->body;
  }
  // A pose keyframe from a file on the server is refused; rotations are the API's way.
  auto r = client().Post(
      "/api/jobs",
      R"({"timeline": {"tracks": [{"intervals": [{"text": "walk in a circle", "start": 0,
          "end": 3, "bodyparts": ["legs"]}]}], "constraints": {"keyframes": [{"time": 1,
          "motion": "/etc/passwd", "frame": 0}]}}})",
      "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 422) << r->body;
  EXPECT_NE(r->body.find("keyframes[0].motion"), std::string::npos) << r->body;
}
