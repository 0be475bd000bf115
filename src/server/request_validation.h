// Validation of the server's request bodies (docs/api.md), before any work is queued: the
// timeline (one, as timeline JSON or the reference text format), the generation options, and
// the mapping of the timeline module's messages to structured locations
// (`tracks[i].intervals[j].field`, or a text line) that the web app puts on its strips.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "stmc/body_part_autofill.h"
#include "stmc/engine.h"
#include "stmc/error.h"
#include "stmc/timeline.h"

namespace stmc::server {

// One problem, located when the message says where: 0-based indices into the timeline JSON's
// tracks[track].intervals[interval], the field (text, start, end, bodyparts, or an option such
// as "options.steps"), or the 1-based line of a text-format timeline. -1 / "" / 0: unknown.
struct FieldError {
  std::string message;
  int track = -1;
  int interval = -1;
  std::string field;
  int line = 0;
};

// An error response: the HTTP status, a message and, for validation failures (422), the
// located errors. Thrown by the validation functions and turned into JSON by the Api.
class ApiError : public std::runtime_error {
 public:
  ApiError(int status, const std::string& message, std::vector<FieldError> errors = {})
      : std::runtime_error(message), status_(status), errors_(std::move(errors)) {}
  int status() const { return status_; }
  const std::vector<FieldError>& errors() const { return errors_; }

 private:
  int status_;
  std::vector<FieldError> errors_;
};

// Reads the location out of a timeline/plan message: "label: tracks[1].intervals[0].end: ..."
// gives track 1, interval 0, field "end"; "label:3: ..." gives line 3. Without a field in the
// path, the field is inferred from the wording (body part / text / start / end) when it names one.
FieldError locate_error(const std::string& message);
// A 422 ApiError for a rejected input (stmc::Error kInvalidInput and friends).
ApiError validation_error(const std::string& message);
// {"error": ..., "errors": [...]} (errors only when there are some).
nlohmann::json error_json(const ApiError& error);
nlohmann::json field_error_json(const FieldError& error);

// The request body as JSON; 400 naming line and column when it is not JSON, or not an object.
nlohmann::json parse_json_body(const std::string& body);
// Rejects keys outside `allowed` (typos) with a 422 naming the key.
void check_keys(const nlohmann::json& object, const std::string& where,
                std::initializer_list<const char*> allowed);

// Exactly one timeline: a timeline JSON object (docs/timeline-format.md) or a string in the
// reference text format. Messages name `label` and the JSON path / line. Syntax only (422).
Timeline parse_one_timeline(const nlohmann::json& value, const std::string& label);

// Where an interval sits in the timeline JSON: its track and its index within that track.
struct IntervalRef {
  int track = 0;
  int interval = 0;
};
IntervalRef interval_ref(const Timeline& timeline, size_t index);

// Body parts the autofill chose for an interval that named none.
struct AutofilledParts {
  IntervalRef where;
  BodyPartSet bodyparts = 0;
  std::string note;  // "timeline: tracks[0].intervals[1]: 'wave' -> right arm (p=0.97)"
};
// Fills the intervals without body parts (BodyPartAutofill); none when `autofill` is null (no
// predictor installed: intervals keep no parts, as in `stmc plan`).
std::vector<AutofilledParts> autofill_body_parts(Timeline& timeline,
                                                 const BodyPartAutofill* autofill);

// The generation options object of POST /api/jobs ({"mode", "overlap", "guidance", "sampler",
// "switch_t", "context", "steps", "seed", "cleanup"}; all optional), checked against the model's
// limits by the engine's rules (validate_generate_options). Sets *total_steps to the steps the job
// will run. 422 with field "options.<key>" on a bad value.
// 422 naming "options.<key>" with `message`; the engine's field "edit" is the API's "base_job".
[[noreturn]] void option_error(const std::string& key, const std::string& message);

GenerateOptions parse_generate_options(const nlohmann::json& options,
                                       const GenerationLimits& limits, int* total_steps);

// The edit options of POST /api/jobs (docs/api.md): `base` is the motion of options.base_job
// (the caller looks the job up; nullptr without one) and options.regenerate the windows on
// `timeline`: a string as the CLI's --regenerate ("2.5-4,1:0") or an array of such strings and
// [start, end] pairs (seconds). 422 naming options.regenerate[i] on a bad window, and when
// regenerate comes without base_job.
void apply_edit_options(const nlohmann::json& options, const Timeline& timeline,
                        std::shared_ptr<const Motion> base, GenerateOptions* g);

// The plan the engine will sample for `options` (plan_generation): every error a job would hit
// before its first denoising step, as a 422 that locates it.
Plan plan_for_options(const Timeline& timeline, const GenerateOptions& options,
                      bool enumerate_alternatives, const GenerationLimits& limits = {});

}  // namespace stmc::server
