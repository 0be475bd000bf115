#include "server/api.h"

#include <exception>

#include "stmc/error.h"
#include "stmc/motion_files.h"
#include "timeline/plan_json.h"

namespace stmc::server {

namespace {

using Json = nlohmann::json;
using OJson = nlohmann::ordered_json;  // responses that embed files keep their key order

template <class J = Json>
ApiResponse json_response(int status, const J& j) {
  ApiResponse r;
  r.status = status;
  r.body = j.dump() + "\n";
  return r;
}

ApiResponse error_response(const ApiError& e) {
  return json_response(e.status(), error_json(e));
}

// "/api/jobs/abc/result" -> {"api", "jobs", "abc", "result"}.
std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> parts;
  std::string cur;
  for (char c : path) {
    if (c == '/') {
      if (!cur.empty()) parts.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) parts.push_back(cur);
  return parts;
}

[[noreturn]] void method_not_allowed(const ApiRequest& r, const char* allowed) {
  throw ApiError(405, r.method + " " + r.path + " is not supported; use " + allowed);
}

Json string_array(const std::vector<std::string>& v) {
  Json a = Json::array();
  for (const auto& s : v) a.push_back(s);
  return a;
}

Json job_json(const JobSnapshot& s) {
  Json j = {{"id", s.id},
            {"status", job_status_name(s.status)},
            {"progress", {{"step", s.step}, {"total", s.total}}},
            {"notes", string_array(s.notes)}};
  if (s.status == JobStatus::kFailed) j["error"] = s.error;
  if (s.motion) {
    j["frames"] = s.motion->n_frames;
    j["fps"] = s.motion->fps;
    j["formats"] = {"json", "bvh", "glb", "npz"};
    j["diagnostics"] = s.diagnostics.empty() ? Json() : Json::parse(s.diagnostics);
  }
  return j;
}

struct ResultFormat {
  const char* name;
  const char* content_type;
};
constexpr ResultFormat kResultFormats[] = {{"json", "application/json"},
                                           {"bvh", "text/plain; charset=utf-8"},
                                           {"glb", "model/gltf-binary"},
                                           {"npz", "application/octet-stream"}};

// The `format` query of a result (default json); 400 for another.
const ResultFormat& result_format(const ApiRequest& r) {
  const auto it = r.query.find("format");
  const std::string format = it == r.query.end() ? "json" : it->second;
  for (const auto& f : kResultFormats)
    if (format == f.name) return f;
  throw ApiError(400, "format=" + format + " is not one of json, bvh, glb, npz");
}

ApiResponse file_response(const Motion& motion, const ResultFormat& fmt, const Motion* bones_from) {
  MotionWriteResult w;
  ApiResponse out;
  out.body = serialize_motion(motion, fmt.name, "motion", &w, bones_from);
  out.content_type = fmt.content_type;
  out.headers.emplace_back("Content-Disposition",
                           std::string("attachment; filename=motion.") + fmt.name);
  for (const auto& warning : w.warnings) out.headers.emplace_back("X-Stmc-Warning", warning);
  return out;
}

}  // namespace

struct Api::PreparedTimeline {
  Timeline timeline;
  std::vector<AutofilledParts> bodyparts;
  std::vector<std::string> warnings;
};

Api::Api(ApiConfig config, JobQueue& queue) : config_(std::move(config)), queue_(queue) {}

ApiResponse Api::handle(const ApiRequest& request) const noexcept {
  // Every failure becomes a JSON error; nothing escapes to the HTTP library's threads.
  try {
    try {
      if (request.body.size() > config_.max_body_bytes) {
        throw ApiError(413, "the request body has " + std::to_string(request.body.size()) +
                                " bytes; at most " + std::to_string(config_.max_body_bytes) +
                                " are accepted");
      }
      return route(request);
    } catch (const ApiError& e) {
      return error_response(e);
    } catch (const Error& e) {
      if (e.code() == ErrorCode::kInvalidInput || e.code() == ErrorCode::kFormat ||
          e.code() == ErrorCode::kUnsupported)
        return error_response(validation_error(e.what()));
      return error_response(ApiError(500, e.what()));
    } catch (const std::bad_alloc&) {
      return error_response(ApiError(503, "out of memory"));
    } catch (const std::exception& e) {
      return error_response(ApiError(500, std::string("internal error: ") + e.what()));
    }
  } catch (...) {
    // Building the error response itself failed (e.g. out of memory).
    ApiResponse r;
    r.status = 500;
    r.body = "{\"error\":\"internal error\"}\n";
    return r;
  }
}

ApiResponse Api::route(const ApiRequest& r) const {
  const std::vector<std::string> p = split_path(r.path);
  const bool get = r.method == "GET" || r.method == "HEAD";
  const bool post = r.method == "POST";
  if (p.size() >= 2 && p[0] == "api") {
    if (p.size() == 2 && p[1] == "health") {
      if (!get) method_not_allowed(r, "GET");
      return health();
    }
    if (p.size() == 3 && p[1] == "timeline" && (p[2] == "parse" || p[2] == "format")) {
      if (!post) method_not_allowed(r, "POST");
      return p[2] == "parse" ? parse_text(r) : format_text(r);
    }
    if (p.size() == 2 && p[1] == "plan") {
      if (!post) method_not_allowed(r, "POST");
      return plan(r);
    }
    if (p.size() == 2 && p[1] == "export") {
      if (!post) method_not_allowed(r, "POST");
      return export_motion(r);
    }
    if (p[1] == "jobs") {
      if (p.size() == 2) {
        if (!post) method_not_allowed(r, "POST");
        return submit(r);
      }
      if (p.size() == 3) {
        if (r.method == "DELETE") return job_cancel(p[2]);
        if (!get) method_not_allowed(r, "GET or DELETE");
        return job_status(p[2]);
      }
      if (p.size() == 4 && p[3] == "cancel") {
        if (!post) method_not_allowed(r, "POST");
        return job_cancel(p[2]);
      }
      if (p.size() == 4 && p[3] == "result") {
        if (!get) method_not_allowed(r, "GET");
        return job_result(p[2], r);
      }
    }
  }
  throw ApiError(404, "no such endpoint: " + r.method + " " + r.path + " (see docs/api.md)");
}

ApiResponse Api::health() const {
  const JobQueueCounts c = queue_.counts();
  const GenerationLimits& lim = config_.limits;
  Json j = {{"status", "ok"},
            {"version", config_.version},
            {"model",
             {{"path", config_.model_path},
              {"fps", lim.fps},
              {"timesteps", lim.timesteps},
              {"guidance", lim.default_guidance},
              {"sampler", sampler_kind_name(lim.default_sampler)},
              {"switch_t",
               lim.default_sampler == SamplerKind::kHybrid ? Json(lim.default_switch_t) : Json()},
              {"context", crop_context_name(lim.default_context)}}},
            {"queue", {{"pending", c.pending}, {"running", c.running}, {"capacity", c.capacity}}},
            {"limits",
             {{"max_body_bytes", config_.max_body_bytes},
              {"max_duration_s", kMaxTimelineSeconds},
              {"max_prompts", kMaxPromptsPerTimeline},
              {"max_text_bytes", kMaxTextBytes},
              {"max_overlap_s", kMaxOverlapSeconds},
              {"max_guidance", kMaxGuidance},
              {"max_steps", lim.timesteps},
              {"kept_results", queue_.limits().max_finished}}},
            {"bodyparts_autofill", config_.autofill != nullptr}};
  return json_response(200, j);
}

ApiResponse Api::parse_text(const ApiRequest& r) const {
  std::vector<Timeline> tls;
  try {
    tls = parse_timelines(r.body, "timeline.txt", TimelineFormat::kText);
  } catch (const Error& e) {
    throw validation_error(e.what());
  }
  if (tls.empty()) {
    throw ApiError(422,
                   "timeline.txt: no timeline; write one interval per line, "
                   "`text # start_seconds # end_seconds # body part [# body part ...]`");
  }
  // Timeline JSON of each; "problems": what validation (not syntax) would reject, so that an
  // importer can load the timeline and show where to fix it.
  OJson all = OJson::array();
  OJson problems = OJson::array();
  for (size_t i = 0; i < tls.size(); ++i) {
    all.push_back(OJson::parse(write_timelines_json({tls[i]})));
    try {
      validate_timeline(tls[i]);
    } catch (const Error& e) {
      OJson fe = OJson::parse(field_error_json(locate_error(e.what())).dump());
      fe["timeline"] = i;
      problems.push_back(fe);
    }
  }
  OJson j = {{"timeline", all[0]}, {"problems", problems}};
  if (tls.size() > 1) j["timelines"] = all;
  return json_response(200, j);
}

ApiResponse Api::format_text(const ApiRequest& r) const {
  Json body = parse_json_body(r.body);
  const Json& value = body.contains("timeline") ? body["timeline"] : body;
  const Timeline tl = parse_one_timeline(value, "timeline");
  ApiResponse out;
  try {
    out.body = write_timelines_text({tl});
  } catch (const Error& e) {
    throw validation_error(e.what());
  }
  out.content_type = "text/plain; charset=utf-8";
  return out;
}

Api::PreparedTimeline Api::prepare(const Json& body) const {
  if (!body.contains("timeline")) {
    throw ApiError(422, "missing key \"timeline\" (a timeline object, docs/timeline-format.md)",
                   {FieldError{"missing key \"timeline\"", -1, -1, "timeline", 0}});
  }
  PreparedTimeline p;
  p.timeline = parse_one_timeline(body["timeline"], "timeline");
  // A pose keyframe from a motion file names a path on the server: the API takes rotations.
  for (size_t i = 0; i < p.timeline.keyframes.size(); ++i) {
    if (p.timeline.keyframes[i].motion.empty()) continue;
    const std::string field = "timeline.constraints.keyframes[" + std::to_string(i) + "].motion";
    const std::string message = field +
                                ": the server reads no files named in a request; give the pose "
                                "as \"rotations\" (22 axis-angle triples)";
    throw ApiError(422, message, {FieldError{message, -1, -1, field, 0}});
  }
  if (config_.autofill == nullptr && BodyPartAutofill::needed(p.timeline) &&
      !config_.autofill_problem.empty()) {
    p.warnings.push_back("intervals without body parts are not filled in: " +
                         config_.autofill_problem);
  }
  {
    std::lock_guard<std::mutex> lock(autofill_mu_);
    p.bodyparts = autofill_body_parts(p.timeline, config_.autofill);
  }
  if (config_.text_warnings) {
    for (auto& w : config_.text_warnings(p.timeline)) p.warnings.push_back(std::move(w));
  }
  return p;
}

ApiResponse Api::plan(const ApiRequest& r) const {
  const Json body = parse_json_body(r.body);
  check_keys(body, "body", {"timeline", "options", "overlap", "mode", "seed"});
  // Top-level overlap/mode/seed (the contract's shape) or the jobs' "options" object.
  Json options = body.contains("options") ? body["options"] : Json::object();
  if (!options.is_object()) parse_generate_options(options, config_.limits, nullptr);  // 422
  for (const char* k : {"overlap", "mode", "seed"})
    if (body.contains(k)) options[k] = body[k];
  const GenerateOptions g = parse_generate_options(options, config_.limits, nullptr);
  PreparedTimeline p = prepare(body);
  Plan plan = plan_for_options(p.timeline, g, true, config_.limits);
  plan.source = "timeline";
  OJson bps = OJson::array();
  for (const auto& a : p.bodyparts) {
    bps.push_back({{"track", a.where.track},
                   {"interval", a.where.interval},
                   {"bodyparts", body_part_names(a.bodyparts)},
                   {"note", a.note}});
  }
  OJson j = OJson::object();
  j["plan"] = timeline::plan_to_json(plan);
  j["bodyparts"] = bps;
  j["warnings"] = p.warnings;
  j["timeline"] = OJson::parse(write_timelines_json({p.timeline}));
  return json_response(200, j);
}

ApiResponse Api::submit(const ApiRequest& r) const {
  const Json body = parse_json_body(r.body);
  check_keys(body, "body", {"timeline", "options"});
  int total = 0;
  const Json options = body.contains("options") ? body["options"] : Json();
  GenerateOptions g = parse_generate_options(options, config_.limits, &total);
  PreparedTimeline p = prepare(body);
  // An edit (docs/editing.md): a finished job's motion, regenerated in the given windows.
  std::shared_ptr<const Motion> base;
  if (options.is_object() && options.contains("base_job"))
    base = finished_motion(options["base_job"]);
  apply_edit_options(options, p.timeline, base, &g);
  JobRequest job;
  // Every planning error before queuing; the worker samples this plan (Engine::sample).
  job.plan = plan_for_options(p.timeline, g, false, config_.limits);
  job.options = g;
  // Jobs of the same options but for the seed may share the denoiser's forwards (JobQueue);
  // edits and constraints run alone.
  if (base == nullptr && !p.timeline.has_constraints()) {
    Json key = options.is_object() ? options : Json::object();
    key.erase("seed");
    job.batch_key = key.dump();
  }
  job.total_steps = total;
  for (const auto& a : p.bodyparts)
    job.notes.push_back("body parts: " + a.note + " (write them in the timeline to override)");
  for (const auto& w : p.warnings) job.notes.push_back("warning: " + w);
  job.timeline = std::move(p.timeline);
  const Json notes = string_array(job.notes);
  const std::optional<std::string> id = queue_.submit(std::move(job));
  if (!id) {
    const JobQueueCounts c = queue_.counts();
    ApiResponse out =
        error_response(ApiError(503, "queue full: " + std::to_string(c.pending) +
                                         " jobs are waiting; try again when one has finished"));
    out.headers.emplace_back("Retry-After", "5");
    return out;
  }
  ApiResponse out = json_response(202, {{"id", *id}, {"status", "queued"}, {"notes", notes}});
  out.headers.emplace_back("Location", "/api/jobs/" + *id);
  return out;
}

std::shared_ptr<const Motion> Api::finished_motion(const Json& id_json) const {
  if (!id_json.is_string()) option_error("base_job", "must be a job id (a string)");
  const std::string id = id_json.get<std::string>();
  const auto s = queue_.find(id);
  if (!s)
    option_error("base_job", "no job " + id + " (unknown, or evicted: the server keeps the last " +
                                 std::to_string(queue_.limits().max_finished) + " finished jobs)");
  if (s->status != JobStatus::kDone || !s->motion)
    option_error("base_job", "job " + id + " is " + job_status_name(s->status) +
                                 "; an edit needs a finished (done) job");
  return s->motion;
}

ApiResponse Api::job_status(const std::string& id) const {
  const auto s = queue_.find(id);
  if (!s)
    throw ApiError(404, "no job " + id + " (unknown, or evicted: the server keeps the last " +
                            std::to_string(queue_.limits().max_finished) + " finished jobs)");
  return json_response(200, job_json(*s));
}

ApiResponse Api::job_cancel(const std::string& id) const {
  const auto s = queue_.cancel(id);
  if (!s) throw ApiError(404, "no job " + id);
  return json_response(200, {{"id", s->id}, {"status", job_status_name(s->status)}});
}

ApiResponse Api::job_result(const std::string& id, const ApiRequest& r) const {
  const ResultFormat& fmt = result_format(r);
  const auto s = queue_.find(id);
  if (!s) throw ApiError(404, "no job " + id);
  if (s->status != JobStatus::kDone) {
    Json j = {{"error", std::string("job ") + id + " is " + job_status_name(s->status) +
                            (s->status == JobStatus::kQueued || s->status == JobStatus::kRunning
                                 ? "; poll /api/jobs/" + id + " until it is done"
                                 : "; it has no result")},
              {"status", job_status_name(s->status)}};
    return json_response(409, j);
  }
  return file_response(*s->motion, fmt, s->skeleton_from.get());
}

// The writers of a job's result, for a motion the client holds (a saved take whose job the
// server no longer has): the body is motion JSON as GET .../result?format=json returns it.
ApiResponse Api::export_motion(const ApiRequest& r) const {
  const ResultFormat& fmt = result_format(r);
  if (r.body.empty())
    throw ApiError(400, "the body is empty; send a motion JSON (GET /api/jobs/<id>/result)");
  const Motion motion = parse_motion_json_text(r.body, "motion");
  return file_response(motion, fmt, nullptr);
}

}  // namespace stmc::server
