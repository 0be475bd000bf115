// Issue 21, the parts that need the torch library: a model file's architecture bounds (defect
// 7) and the HTTP server (defects 6 and 9 over the API, 16's NUL path; the server limits of
// docs/reliability.md), over raw loopback sockets so that each limit is hit exactly.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "model/mdm_denoiser.h"
#include "model/model_file.h"
#include "motion/synthetic_motion.h"
#include "server/api.h"
#include "server/http_request.h"
#include "server/http_server.h"
#include "server/job_queue.h"
#include "server/request_validation.h"
#include "stmc/error.h"
#include "test_support.h"

namespace {

using namespace stmc;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

// ---- 7: architecture bounds ------------------------------------------------------------------

TEST(HardeningModel, Defect07HugeArchitectureIsRejectedBeforeAnyAllocation) {
  model::MdmConfig c;
  c.latent_dim = 32, c.num_layers = 1, c.num_heads = 4, c.ff_size = 48, c.n_text_tokens = 1;
  io::SafeTensors st = model::MdmModel::random(c, 3)->to_model_file().to_safetensors();
  // latent_dim 1e6: out of range (before: the module was built to list its shapes, 8 TB).
  nlohmann::json arch = nlohmann::json::parse(st.metadata().at("architecture"));
  arch["latent_dim"] = 1000000;
  st.set_metadata("architecture", arch.dump());
  const std::string msg = test::error_message_of([&] { model::ModelFile::parse(st, "big.st"); });
  EXPECT_NE(msg.find("latent_dim 1000000 is not in 2..8192"), std::string::npos) << msg;
  // In range, but far more weights than the file holds: rejected by the size check.
  arch["latent_dim"] = 8192;
  arch["ff_size"] = 65536;
  arch["num_layers"] = 256;
  arch["num_heads"] = 8;
  st.set_metadata("architecture", arch.dump());
  const auto t0 = Clock::now();
  const std::string msg2 = test::error_message_of([&] { model::ModelFile::parse(st, "big.st"); });
  EXPECT_NE(msg2.find("needs at least"), std::string::npos) << msg2;
  EXPECT_LT(ms_since(t0), 2000);
  // Integers beyond int: named, not truncated.
  arch["latent_dim"] = 4294967298LL;
  st.set_metadata("architecture", arch.dump());
  EXPECT_NE(test::error_message_of([&] {
              model::ModelFile::parse(st, "big.st");
            }).find("must be an integer of at most 2^30"),
            std::string::npos);
}

TEST(HardeningCli, Defect16MissingInputExitsTwoForGenerateAndConvert) {
  // Before: 1 for generate (an I/O error), 2 for convert.
  const std::string dir = test::temp_dir("h_missing_torch");
  for (const std::string& cmd : {"generate " + dir + "/none.txt -o " + dir + "/o.json",
                                 "convert " + dir + "/none.pt -o " + dir + "/o.safetensors"}) {
    EXPECT_EQ(test::run_stmc(cmd), 2) << cmd;
  }
  EXPECT_EQ(test::run_stmc("generate " + dir + " -o " + dir + "/o.json"), 2);
  EXPECT_FALSE(std::filesystem::exists(dir + "/o.json"));
}

// ---- the server ------------------------------------------------------------------------------

// A raw client: what it sends is exactly what a test writes.
class Raw {
 public:
  explicit Raw(int port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a = {};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ok_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  }
  ~Raw() {
    if (fd_ >= 0) ::close(fd_);
  }
  bool ok() const { return ok_; }
  bool send(const std::string& s) {
    return ::send(fd_, s.data(), s.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(s.size());
  }
  // Everything until the server closes, or `timeout_ms` passes; a whole response when
  // `one_response` (by its Content-Length).
  std::string read(int timeout_ms, bool one_response = true) {
    std::string out;
    const auto t0 = Clock::now();
    while (ms_since(t0) < timeout_ms) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      char buf[65536];
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) {
        closed_ = true;
        break;
      }
      out.append(buf, static_cast<size_t>(n));
      if (one_response && complete(out)) break;
    }
    return out;
  }
  bool closed() const { return closed_; }

  static bool complete(const std::string& r) {
    const size_t e = r.find("\r\n\r\n");
    if (e == std::string::npos) return false;
    const size_t cl = r.find("Content-Length: ");
    if (cl == std::string::npos || cl > e) return true;
    return r.size() >= e + 4 + std::stoul(r.substr(cl + 16));
  }
  static int status(const std::string& r) {
    return r.size() > 12 && r.rfind("HTTP/1.", 0) == 0 ? std::stoi(r.substr(9, 3)) : 0;
  }

 private:
  int fd_ = -1;
  bool ok_ = false;
  bool closed_ = false;
};

class HardeningServer : public ::testing::Test {
 protected:
  void start(server::HttpServerOptions ho = {}) {
    queue_ = std::make_unique<server::JobQueue>(
        [](const server::JobRequest&, const GenerateOptions&, std::vector<std::string>&) {
          return motion::make_synthetic_motion("walk", 20);
        },
        server::JobQueueLimits{4, 8});
    server::ApiConfig config;
    config.max_body_bytes = 64 * 1024;
    config.limits.timesteps = 100;
    api_ = std::make_unique<server::Api>(config, *queue_);
    web_ = test::temp_dir("hardening_web");
    std::ofstream(web_ + "/index.html") << "<!doctype html><title>editor</title>\n";
    ho.port = 0;
    ho.web_root = web_;
    http_ = std::make_unique<server::HttpServer>(*api_, ho);
    port_ = http_->bind();
    thread_ = std::thread([this] { http_->run(); });
    for (int i = 0; i < 200 && health_ms() < 0; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  void TearDown() override {
    if (http_) http_->stop();
    if (thread_.joinable()) thread_.join();
    if (queue_) queue_->shutdown();
  }
  // One GET /api/health on a new connection: its time in ms, or -1 without a 200.
  double health_ms() {
    const auto t0 = Clock::now();
    Raw c(port_);
    if (!c.ok() || !c.send("GET /api/health HTTP/1.1\r\nHost: x\r\n\r\n")) return -1;
    const std::string r = c.read(2000);
    return Raw::status(r) == 200 ? ms_since(t0) : -1;
  }
  std::string request(const std::string& raw, int timeout_ms = 3000) {
    Raw c(port_);
    c.send(raw);
    return c.read(timeout_ms);
  }

  std::unique_ptr<server::JobQueue> queue_;
  std::unique_ptr<server::Api> api_;
  std::unique_ptr<server::HttpServer> http_;
  std::thread thread_;
  std::string web_;
  int port_ = 0;
};

TEST_F(HardeningServer, Defect06NumberOverflowInABodyIs400Not500) {
  start();
  const std::string body =
      R"({"timeline": {"tracks": [{"intervals": [{"text": "walk", "start": 0, "end": 1e400}]}]}})";
  const std::string r =
      request("POST /api/plan HTTP/1.1\r\nContent-Length: " + std::to_string(body.size()) +
              "\r\n\r\n" + body);
  EXPECT_EQ(Raw::status(r), 400) << r;
  EXPECT_NE(r.find("number overflow"), std::string::npos) << r;
  // And a duplicate key.
  try {
    server::parse_json_body(R"({"timeline": 1, "timeline": 2})");
    ADD_FAILURE() << "no error";
  } catch (const server::ApiError& e) {
    EXPECT_EQ(e.status(), 400);
    EXPECT_NE(std::string(e.what()).find("duplicate key \"timeline\""), std::string::npos);
  }
}

TEST_F(HardeningServer, Defect09SlowClientsDoNotStarveHealth) {
  start();
  // 10 (and then 100) slowloris clients: each sends a part of a head and stalls. Before, 10 of
  // them held every handler thread and /api/health went unanswered for 16 s.
  std::vector<std::unique_ptr<Raw>> slow;
  for (int i = 0; i < 100; ++i) {
    slow.push_back(std::make_unique<Raw>(port_));
    slow.back()->send("POST /api/plan HTTP/1.1\r\nContent-Length: 100\r\nX-Slow: ");
  }
  double worst = 0;
  for (int i = 0; i < 20; ++i) {
    const double ms = health_ms();
    ASSERT_GE(ms, 0) << "health did not answer";
    worst = std::max(worst, ms);
  }
  EXPECT_LT(worst, 100.0);
}

TEST_F(HardeningServer, Defect09HeaderCountAndSizeAreLimited) {
  start();
  std::string many = "GET /api/health HTTP/1.1\r\n";
  for (int i = 0; i < 101; ++i) many += "X-H" + std::to_string(i) + ": 1\r\n";
  EXPECT_EQ(Raw::status(request(many + "\r\n")), 431);
  std::string hundred = "GET /api/health HTTP/1.1\r\n";
  for (int i = 0; i < 100; ++i) hundred += "X-H" + std::to_string(i) + ": 1\r\n";
  EXPECT_EQ(Raw::status(request(hundred + "\r\n")), 200);
  // 100k headers are refused as soon as the head passes 16 KiB, without reading them all.
  const std::string big = "GET /api/health HTTP/1.1\r\nX-Big: " + std::string(20000, 'a');
  EXPECT_EQ(Raw::status(request(big)), 431);
  EXPECT_EQ(Raw::status(request("GET /" + std::string(9000, 'a') + " HTTP/1.1\r\n\r\n")), 414);
}

TEST_F(HardeningServer, BodyLimitAndChunkedBodies) {
  start();
  // Larger than max_body_bytes: 413 from the head alone, before the body is read.
  EXPECT_EQ(Raw::status(request("POST /api/plan HTTP/1.1\r\nContent-Length: 70000\r\n\r\n")), 413);
  EXPECT_EQ(Raw::status(request("POST /api/plan HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n")),
            501);
  EXPECT_EQ(Raw::status(request("POST /api/plan HTTP/1.1\r\nContent-Length: 1\r\nContent-Length:"
                                " 2\r\n\r\nab")),
            400);
}

TEST_F(HardeningServer, ReadTimeoutsCloseStalledRequests) {
  server::HttpServerOptions ho;
  ho.head_timeout_s = 0.3;
  ho.body_timeout_s = 0.6;
  ho.idle_timeout_s = 0.3;
  start(ho);
  {
    Raw c(port_);
    c.send("GET /api/health HTTP/1.1\r\n");  // never finished
    const auto t0 = Clock::now();
    const std::string r = c.read(3000, false);
    EXPECT_EQ(Raw::status(r), 408);
    EXPECT_LT(ms_since(t0), 2000);
  }
  {
    Raw c(port_);
    c.send("POST /api/plan HTTP/1.1\r\nContent-Length: 10\r\n\r\nabc");  // body never finished
    EXPECT_EQ(Raw::status(c.read(3000, false)), 408);
  }
  {
    Raw c(port_);  // an idle keep-alive connection is closed
    c.send("GET /api/health HTTP/1.1\r\n\r\n");
    c.read(1000);
    const auto t0 = Clock::now();
    c.read(3000, false);
    EXPECT_TRUE(c.closed());
    EXPECT_LT(ms_since(t0), 2000);
  }
}

TEST_F(HardeningServer, ConnectionLimitEvictsTheOldestStalledClient) {
  server::HttpServerOptions ho;
  ho.max_connections = 8;
  start(ho);
  std::vector<std::unique_ptr<Raw>> slow;
  for (int i = 0; i < 30; ++i) {
    slow.push_back(std::make_unique<Raw>(port_));
    slow.back()->send("GET /api/health HTTP/1.1\r\nX-Slow: ");
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  // Health still answers: each new connection makes room by closing the oldest stalled one.
  for (int i = 0; i < 5; ++i) EXPECT_GE(health_ms(), 0);
  // The first slow clients were closed.
  EXPECT_TRUE(slow[0]->read(1000, false).empty() && slow[0]->closed());
}

TEST_F(HardeningServer, Defect16NulInAStaticPathIsRejected) {
  start();
  // /index.html%00.js served index.html as JavaScript.
  const std::string r = request("GET /index.html%00.js HTTP/1.1\r\n\r\n");
  EXPECT_EQ(Raw::status(r), 400) << r;
  EXPECT_EQ(r.find("<title>editor"), std::string::npos);
  EXPECT_EQ(Raw::status(request("GET /../../etc/passwd HTTP/1.1\r\n\r\n")), 404);
  EXPECT_EQ(Raw::status(request("GET /%2e%2e/etc/passwd HTTP/1.1\r\n\r\n")), 404);
  EXPECT_EQ(Raw::status(request("GET /a%5c..%5cindex.html HTTP/1.1\r\n\r\n")), 400);
  const std::string ok = request("GET / HTTP/1.1\r\n\r\n");
  EXPECT_EQ(Raw::status(ok), 200);
  EXPECT_NE(ok.find("text/html"), std::string::npos);
  EXPECT_FALSE(server::static_file_path(std::string("/a\0.js", 6)));
}

TEST_F(HardeningServer, KeepAlivePipeliningAndExpectContinue) {
  start();
  Raw c(port_);
  c.send("GET /api/health HTTP/1.1\r\n\r\nGET /api/health HTTP/1.1\r\n\r\n");
  std::string both = c.read(2000, false);
  size_t n = 0;
  for (size_t p = 0; (p = both.find("HTTP/1.1 200", p)) != std::string::npos; ++p) ++n;
  EXPECT_EQ(n, 2u);
  Raw e(port_);
  const std::string body = R"({"text": "walk # 0 # 2 # legs\n"})";
  e.send("POST /api/timeline/parse HTTP/1.1\r\nExpect: 100-continue\r\nContent-Length: " +
         std::to_string(body.size()) + "\r\n\r\n");
  EXPECT_EQ(Raw::status(e.read(1000, false)), 100);
}

TEST_F(HardeningServer, FullHandlerQueueHoldsRequestsButNotHealth) {
  server::HttpServerOptions ho;
  ho.workers = 1;
  ho.max_waiting = 0;  // no room for the handlers at all: the bound itself
  start(ho);
  // A request that needs a handler waits in its connection (back-pressure, no error)...
  Raw c(port_);
  c.send("GET /api/jobs/none HTTP/1.1\r\n\r\n");
  EXPECT_EQ(c.read(500), "");
  EXPECT_FALSE(c.closed());
  // ...while health is answered on the loop.
  const double ms = health_ms();
  EXPECT_GE(ms, 0);
  EXPECT_LT(ms, 100);
}

}  // namespace
