// `stmc serve`: the HTTP API (docs/api.md) and the web app on one port. One worker thread owns
// the Engine and runs the jobs one at a time behind a bounded queue; the HTTP threads only
// validate, queue and read. SIGINT/SIGTERM stop it: the listener closes, queued jobs are
// cancelled, the running one stops after its current denoising step.
#ifdef STMC_WITH_TORCH

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "cli_generation.h"
#include "command.h"
#include "evaluator/prompt_scores.h"
#include "server/api.h"
#include "server/generation_job.h"
#include "server/http_server.h"
#include "server/job_queue.h"
#include "stmc/body_part_autofill.h"
#include "stmc/engine.h"
#include "stmc/error.h"
#include "stmc/shipped_models.h"

namespace {

using namespace stmc;

struct ServeOptions {
  std::string host = "127.0.0.1";
  int port = 8080;
  app::ModelCliOptions files;
  std::string web;
  int queue = 8;
  int keep = 32;
  int batch = 1;
  int max_body_mib = 8;
  int threads = 0;
  bool no_cleanup = false;
};

// The web app: --web, else web/ of the checkout (found like the shipped models: the working
// folder, then the folders above the executable). Empty when there is none.
std::string find_web_root(const std::string& flag) {
  if (!flag.empty()) return flag;
  try {
    const std::string index = find_shipped_model("web/index.html", "STMC_WEB_INDEX", "");
    return index.substr(0, index.size() - std::string("/index.html").size());
  } catch (const Error&) {
    return "";
  }
}

bool is_loopback(const std::string& host) {
  return host == "127.0.0.1" || host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

// SIGINT/SIGTERM: the handler only writes a byte to a pipe (async-signal-safe); a watcher thread
// reads it and stops the server. A handler, not a blocked mask, because libtorch may have started
// threads of its own before we could block signals in them.
int g_signal_pipe[2] = {-1, -1};
std::atomic<int> g_signal{0};

extern "C" void on_stop_signal(int sig) {
  g_signal = sig;
  const char byte = 1;
  [[maybe_unused]] const ssize_t n = write(g_signal_pipe[1], &byte, 1);
}

int run_serve(const ServeOptions& o) {
  if (pipe(g_signal_pipe) != 0) throw_io("stmc serve: cannot create a pipe");
  struct sigaction sa = {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  const std::string model_path = o.files.model.empty() ? default_generator_model() : o.files.model;
  Engine engine = Engine::load(model_path, o.files.text_table);

  server::ApiConfig config;
  config.model_path = model_path;
  config.limits = engine.limits();
  config.max_body_bytes = static_cast<size_t>(o.max_body_mib) << 20;
  // text_warnings only reads the model's vocabulary: safe beside the worker's generate().
  config.text_warnings = [&engine](const Timeline& tl) { return engine.text_warnings(tl); };
  std::optional<BodyPartAutofill> autofill;
  try {
    autofill = BodyPartAutofill::load(o.files.bodyparts_model);
    config.autofill = &*autofill;
  } catch (const Error& e) {
    if (!o.files.bodyparts_model.empty()) throw;  // asked for by name: a real error
    config.autofill_problem = e.what();
    std::fprintf(stderr, "warning: no body-part predictor (%s); intervals must name their parts\n",
                 e.what());
  }

  // The worker: the only user of engine.generate().
  // The prompts' evaluator percentiles in the jobs' diagnostics, when the shipped evaluator and
  // its calibration are at hand.
  std::string problem;
  const std::optional<evaluator::PromptScorer> scorer =
      evaluator::load_shipped_prompt_scorer(&problem);
  if (!problem.empty())
    std::fprintf(stderr, "warning: no prompt scores in the diagnostics: %s\n", problem.c_str());
  server::PromptScoring score;
  if (scorer)
    score = [&scorer](const Motion& m, const Timeline& tl, eval::MotionDiagnostics& d) {
      scorer->score(m, tl, d);
    };
  const int threads = o.threads;
  const bool no_cleanup = o.no_cleanup;
  // Waiting jobs of the same settings are sampled together, up to --batch (their motions are
  // each job's own: GenerateOptions::seeds).
  const auto worker_options = [threads, no_cleanup](const GenerateOptions& options) {
    GenerateOptions g = options;
    g.threads = threads;
    if (no_cleanup) g.cleanup = false;
    return g;
  };
  server::JobQueue queue(
      [&engine, &score, worker_options](const server::JobRequest& job,
                                        const GenerateOptions& options, std::vector<std::string>&) {
        return server::run_generation_job(engine, job, worker_options(options), score);
      },
      server::JobQueueLimits{o.queue, o.keep, o.batch},
      [&engine, &score, worker_options](const std::vector<const server::JobRequest*>& jobs,
                                        const GenerateOptions& options) {
        return server::run_generation_batch(engine, jobs, worker_options(options), score);
      });
  server::Api api(config, queue);

  server::HttpServerOptions ho;
  ho.host = o.host;
  ho.port = o.port;
  ho.web_root = find_web_root(o.web);
  server::HttpServer http(api, ho);
  http.bind();

  std::atomic<bool> done{false};
  std::thread watcher([&] {
    char byte = 0;
    while (read(g_signal_pipe[0], &byte, 1) < 0 && errno == EINTR) {
    }
    if (done) return;  // woken by the main thread below
    std::fprintf(stderr, "stmc serve: %s, stopping\n", g_signal == SIGINT ? "SIGINT" : "SIGTERM");
    queue.shutdown();
    // stop() is a no-op until the listener runs: repeat until run() has returned.
    while (!done) {
      http.stop();
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });

  if (!is_loopback(o.host)) {
    std::fprintf(stderr,
                 "warning: listening on %s: anyone who can reach this machine can use the API "
                 "(there is no authentication)\n",
                 o.host.c_str());
  }
  std::printf(
      "stmc serve: listening on %s (model %s, %d diffusion steps; queue %d, batch %d; web %s)\n",
      http.url().c_str(), model_path.c_str(), engine.timesteps(), o.queue, o.batch,
      ho.web_root.empty() ? "not installed" : ho.web_root.c_str());
  std::fflush(stdout);
  http.run();
  done = true;
  on_stop_signal(0);  // wakes the watcher if no signal came
  watcher.join();
  queue.shutdown();
  std::printf("stmc serve: stopped\n");
  return app::kExitOk;
}

STMC_REGISTER_COMMAND(
    "serve", "Serve the HTTP API and the web timeline editor (docs/api.md)", [](CLI::App* sub) {
      auto o = std::make_shared<ServeOptions>();
      sub->add_option("--host", o->host,
                      "Address to listen on (127.0.0.1: this machine only; 0.0.0.0: everyone)");
      sub->add_option("--port", o->port, "TCP port (8080; 0: any free port)")
          ->check(CLI::Range(0, 65535));
      app::add_model_options(sub, o->files);
      sub->add_option("--web", o->web,
                      "Folder of the web app (default: web/ of the checkout beside the program)");
      sub->add_option("--queue", o->queue, "Jobs that may wait; more get 503 (8)")
          ->check(CLI::Range(1, 10000));
      sub->add_option("--keep", o->keep, "Finished jobs kept in memory, oldest evicted (32)")
          ->check(CLI::Range(1, 10000));
      sub->add_option("--batch", o->batch,
                      "Waiting jobs of the same settings sampled together, in the same denoiser "
                      "forwards (1: one at a time); each keeps its own seed's motion. On this "
                      "CPU engine it saves no time (docs/performance.md)")
          ->check(CLI::Range(1, 64));
      sub->add_option("--max-body", o->max_body_mib,
                      "Largest request body in MiB; more gets 413 (8: a motion of about 5 "
                      "minutes for POST /api/export)")
          ->check(CLI::Range(1, 1024));
      sub->add_flag("--no-cleanup", o->no_cleanup,
                    "Every job returns its motion as decoded (no one-skeleton fit, no foot "
                    "clean-up), whatever its \"cleanup\" option says");
      sub->add_option("--threads", o->threads, "CPU threads for the model (0: libtorch's default)")
          ->check(CLI::Range(0, 256));
      return [o] { return run_serve(*o); };
    });

}  // namespace

#endif  // STMC_WITH_TORCH
