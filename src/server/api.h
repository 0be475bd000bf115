// The HTTP API of `stmc serve` (docs/api.md) without the sockets: a request (method, path,
// query, body) in, a response (status, content type, body) out. http_server.cpp serves it over
// sockets; tests call it directly as well as over loopback. handle() never throws: every
// failure becomes a JSON error with its status (400 bad JSON, 404, 405, 409, 413, 422, 503, 500).
#pragma once

#include <cstddef>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "server/job_queue.h"
#include "server/request_validation.h"
#include "stmc/body_part_autofill.h"
#include "stmc/timeline.h"

namespace stmc::server {

struct ApiRequest {
  std::string method;  // "GET", "POST", "DELETE", ...
  std::string path;    // "/api/jobs/0123abcd", no query
  std::map<std::string, std::string> query;
  std::string body;
};

struct ApiResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
};

// Request bodies larger than this are rejected with 413 (`stmc serve --max-body`). The largest
// valid timeline, 64 prompts of 1000 bytes, is ~80 kB of JSON; a motion JSON for POST
// /api/export is ~1.3 kB a frame, so 8 MiB holds about 5 minutes at 20 fps.
inline constexpr size_t kDefaultMaxBodyBytes = size_t(8) << 20;

struct ApiConfig {
  std::string version = "0.1.0";
  std::string model_path;
  // The model's (Engine::limits): what a job may ask for, and what it gets when it asks for
  // nothing. The engine's rules check requests against them.
  GenerationLimits limits;
  size_t max_body_bytes = kDefaultMaxBodyBytes;
  // The model's notes on a timeline's texts (Engine::text_warnings); may be empty.
  std::function<std::vector<std::string>(const Timeline&)> text_warnings;
  // The body-part predictor for intervals without parts; null: none installed, and
  // `autofill_problem` says why (reported as a warning when it would have been used).
  const BodyPartAutofill* autofill = nullptr;
  std::string autofill_problem;
};

class Api {
 public:
  Api(ApiConfig config, JobQueue& queue);
  ApiResponse handle(const ApiRequest& request) const noexcept;
  const ApiConfig& config() const { return config_; }

 private:
  ApiResponse route(const ApiRequest& request) const;
  ApiResponse health() const;
  ApiResponse parse_text(const ApiRequest& request) const;
  ApiResponse format_text(const ApiRequest& request) const;
  ApiResponse plan(const ApiRequest& request) const;
  ApiResponse submit(const ApiRequest& request) const;
  ApiResponse job_status(const std::string& id) const;
  ApiResponse job_cancel(const std::string& id) const;
  ApiResponse job_result(const std::string& id, const ApiRequest& request) const;
  ApiResponse export_motion(const ApiRequest& request) const;

  // Parses "timeline", fills missing body parts, collects warnings (autofill and text).
  struct PreparedTimeline;
  PreparedTimeline prepare(const nlohmann::json& body) const;
  // options.base_job: the motion of that finished job; 422 naming options.base_job otherwise.
  std::shared_ptr<const Motion> finished_motion(const nlohmann::json& id) const;

  ApiConfig config_;
  JobQueue& queue_;
  mutable std::mutex autofill_mu_;  // the predictor is used from several handler threads
};

}  // namespace stmc::server
