#include "server/request_validation.h"

#include <limits>
#include <regex>

#include "core/json_input.h"

namespace stmc::server {

namespace {

using Json = nlohmann::json;

// The message with its quoted texts removed, so that a prompt's own words ("... end ...") are
// not mistaken for the field.
std::string without_quotes(const std::string& s) {
  std::string out;
  bool in_quote = false;
  for (char c : s) {
    if (c == '"') {
      in_quote = !in_quote;
      continue;
    }
    if (!in_quote) out += c;
  }
  return out;
}

// The field a message is about, from its wording: the timeline module says "body part",
// "the text", "start ..." or "end ...". Earliest mention wins; body parts first because plan
// errors ("no body part changes text ... starts at frame") are fixed by changing the parts.
std::string infer_field(const std::string& rest) {
  const std::string s = without_quotes(rest);
  if (s.find("body part") != std::string::npos) return "bodyparts";
  size_t best = std::string::npos;
  std::string field;
  const std::pair<const char*, const char*> words[] = {
      {"text", "text"}, {"start", "start"}, {"end", "end"}};
  for (const auto& [word, name] : words) {
    const std::regex re(std::string("\\b") + word);
    std::smatch m;
    if (std::regex_search(s, m, re) && static_cast<size_t>(m.position(0)) < best) {
      best = static_cast<size_t>(m.position(0));
      field = name;
    }
  }
  return field;
}

const char* json_type(const Json& j) {
  if (j.is_null()) return "null";
  if (j.is_object()) return "an object";
  if (j.is_array()) return "an array";
  if (j.is_string()) return "a string";
  if (j.is_boolean()) return "a boolean";
  if (j.is_number()) return "a number";
  return "a value";
}

double option_number(const Json& j, const std::string& key) {
  if (!j.is_number()) option_error(key, std::string("must be a number, not ") + json_type(j));
  return j.get<double>();
}

int option_int(const Json& j, const std::string& key) {
  if (!j.is_number_integer()) option_error(key, "must be an integer");
  const bool fits = j.is_number_unsigned()
                        ? j.get<uint64_t>() <= uint64_t{std::numeric_limits<int>::max()}
                        : j.get<int64_t>() >= std::numeric_limits<int>::min() &&
                              j.get<int64_t>() <= std::numeric_limits<int>::max();
  if (!fits) option_error(key, j.dump() + " is far out of range");
  return j.get<int>();
}

std::string option_string(const Json& j, const std::string& key) {
  if (!j.is_string()) option_error(key, std::string("must be a string, not ") + json_type(j));
  return j.get<std::string>();
}

}  // namespace

// The API's key for an option the engine names: the engine's edit base is options.base_job.
static std::string api_key(const std::string& field) {
  return field == "edit" ? "base_job" : field;
}

void option_error(const std::string& engine_key, const std::string& message) {
  const std::string key = api_key(engine_key);
  FieldError e;
  e.field = "options." + key;
  e.message = "options." + key + ": " + message;
  throw ApiError(422, e.message, {e});
}

FieldError locate_error(const std::string& message) {
  FieldError e;
  e.message = message;
  static const std::regex kPath(R"(tracks\[(\d+)\]\.intervals\[(\d+)\](\.([A-Za-z_]+))?)");
  static const std::regex kLine(R"(^[^\s:]+:(\d+)(:\d+)?: )");
  std::smatch m;
  if (std::regex_search(message, m, kPath)) {
    e.track = std::stoi(m[1].str());
    e.interval = std::stoi(m[2].str());
    if (m[4].matched) {
      e.field = m[4].str();
      if (e.field != "text" && e.field != "start" && e.field != "end" && e.field != "bodyparts" &&
          e.field != "index")
        e.field.clear();
    }
    if (e.field.empty()) e.field = infer_field(message.substr(m.position(0) + m.length(0)));
  } else if (std::regex_search(message, m, kLine)) {
    e.line = std::stoi(m[1].str());
    e.field = infer_field(message.substr(m.position(0) + m.length(0)));
  }
  return e;
}

ApiError validation_error(const std::string& message) {
  return ApiError(422, message, {locate_error(message)});
}

Json field_error_json(const FieldError& e) {
  Json j = {{"message", e.message}};
  if (e.track >= 0) j["track"] = e.track;
  if (e.interval >= 0) j["interval"] = e.interval;
  if (!e.field.empty()) j["field"] = e.field;
  if (e.line > 0) j["line"] = e.line;
  return j;
}

Json error_json(const ApiError& error) {
  Json j = {{"error", error.what()}};
  if (!error.errors().empty()) {
    j["errors"] = Json::array();
    for (const auto& e : error.errors()) j["errors"].push_back(field_error_json(e));
  }
  return j;
}

Json parse_json_body(const std::string& body) {
  Json doc;
  if (const auto bad = core::parse_json_input(body, doc)) {
    if (bad->byte == std::string::npos)
      throw ApiError(400, "the request body is not valid JSON: " +
                              (bad->path.empty() ? "" : bad->path + ": ") + bad->message);
    throw ApiError(400, "the request body is not JSON (at byte " + std::to_string(bad->byte + 1) +
                            "): " + bad->message);
  }
  if (!doc.is_object()) {
    throw ApiError(400,
                   std::string("the request body must be a JSON object, not ") + json_type(doc));
  }
  return doc;
}

void check_keys(const Json& object, const std::string& where,
                std::initializer_list<const char*> allowed) {
  for (auto it = object.begin(); it != object.end(); ++it) {
    bool ok = false;
    for (const char* k : allowed) ok = ok || it.key() == k;
    if (ok) continue;
    std::string list;
    for (const char* k : allowed) list += std::string(list.empty() ? "" : ", ") + "\"" + k + "\"";
    FieldError e;
    e.message =
        where + ": unknown key \"" + core::excerpt(it.key(), 60) + "\"; allowed keys: " + list;
    e.field = it.key();
    throw ApiError(422, e.message, {e});
  }
}

Timeline parse_one_timeline(const Json& value, const std::string& label) {
  std::vector<Timeline> tls;
  try {
    if (value.is_object()) {
      tls = parse_timelines(value.dump(), label, TimelineFormat::kJson);
    } else if (value.is_string()) {
      tls = parse_timelines(value.get<std::string>(), label, TimelineFormat::kText);
    } else {
      throw ApiError(422, std::string("\"timeline\" must be a timeline object (or a string in the "
                                      "reference text format), not ") +
                              json_type(value));
    }
  } catch (const Error& e) {
    throw validation_error(e.what());
  }
  if (tls.size() != 1) {
    throw ApiError(422,
                   label + ": expected one timeline, got " + std::to_string(tls.size()) +
                       (tls.empty() ? "; add at least one interval" : "; send them one at a time"));
  }
  return std::move(tls[0]);
}

IntervalRef interval_ref(const Timeline& timeline, size_t index) {
  static const std::regex kPath(R"(tracks\[(\d+)\]\.intervals\[(\d+)\])");
  const TimelineInterval& iv = timeline.intervals.at(index);
  std::smatch m;
  if (std::regex_search(iv.location, m, kPath)) {
    return {std::stoi(m[1].str()), std::stoi(m[2].str())};
  }
  // Text-format timelines: the JSON writer lists a track's intervals in file order.
  IntervalRef r{iv.track, 0};
  for (size_t k = 0; k < index; ++k)
    if (timeline.intervals[k].track == iv.track) ++r.interval;
  return r;
}

std::vector<AutofilledParts> autofill_body_parts(Timeline& timeline,
                                                 const BodyPartAutofill* autofill) {
  std::vector<AutofilledParts> out;
  if (autofill == nullptr || !BodyPartAutofill::needed(timeline)) return out;
  std::vector<size_t> empty;
  for (size_t i = 0; i < timeline.intervals.size(); ++i)
    if (timeline.intervals[i].bodyparts == 0) empty.push_back(i);
  std::vector<std::string> notes;
  try {
    notes = autofill->fill(timeline);
  } catch (const Error& e) {
    throw validation_error(e.what());
  }
  // One note per filled interval, in file order (text/body_part_fill.h).
  for (size_t k = 0; k < empty.size(); ++k) {
    AutofilledParts a;
    a.where = interval_ref(timeline, empty[k]);
    a.bodyparts = timeline.intervals[empty[k]].bodyparts;
    a.note = k < notes.size() ? notes[k] : std::string();
    out.push_back(std::move(a));
  }
  return out;
}

GenerateOptions parse_generate_options(const Json& options, const GenerationLimits& limits,
                                       int* total_steps) {
  GenerateOptions g;
  if (options.is_null()) {
    if (total_steps) *total_steps = generation_steps(g, limits);
    return g;
  }
  if (!options.is_object()) {
    FieldError e{std::string("\"options\" must be an object, not ") + json_type(options), -1, -1,
                 "options", 0};
    throw ApiError(422, e.message, {e});
  }
  check_keys(options, "options",
             {"mode", "overlap", "guidance", "sampler", "switch_t", "context", "steps", "seed",
              "cleanup", "base_job", "regenerate", "edit_margin", "waypoint_method", "precision"});
  // The JSON types here; the values' rules are the engine's (validate_generate_options), whose
  // reasons follow the key: "options.steps: 7 is not in 0..10 (...)".
  try {
    if (options.contains("cleanup")) {
      if (!options["cleanup"].is_boolean())
        option_error("cleanup",
                     "must be true (the default: one skeleton, foot contacts held; "
                     "docs/cleanup.md) or false (the motion as decoded)");
      g.cleanup = options["cleanup"].get<bool>();
    }
    if (options.contains("mode"))
      g.mode = parse_generation_mode(option_string(options["mode"], "mode"));
    if (options.contains("sampler"))
      g.sampler = parse_sampler_kind(option_string(options["sampler"], "sampler"));
    if (options.contains("context"))
      g.context = parse_crop_context(option_string(options["context"], "context"));
    if (options.contains("switch_t")) g.switch_t = option_int(options["switch_t"], "switch_t");
    if (options.contains("overlap") && !options["overlap"].is_null())
      g.overlap_s = option_number(options["overlap"], "overlap");
    if (options.contains("guidance")) g.guidance = option_number(options["guidance"], "guidance");
    if (options.contains("seed")) {
      const Json& s = options["seed"];
      if (!s.is_number_integer() || (!s.is_number_unsigned() && s.get<int64_t>() < 0))
        option_error("seed", "must be a non-negative integer");
      g.seed = s.get<uint64_t>();
    }
    if (options.contains("steps")) g.steps = option_int(options["steps"], "steps");
    if (options.contains("waypoint_method"))
      g.waypoint_method =
          parse_waypoint_method(option_string(options["waypoint_method"], "waypoint_method"));
    if (options.contains("precision"))
      g.precision = parse_precision(option_string(options["precision"], "precision"));
    if (options.contains("edit_margin"))
      g.edit_margin_s = option_number(options["edit_margin"], "edit_margin");
    validate_generate_options(g, limits);
  } catch (const OptionError& e) {
    option_error(e.field(), e.reason());
  }
  if (total_steps) *total_steps = generation_steps(g, limits);
  return g;
}

void apply_edit_options(const Json& options, const Timeline& timeline,
                        std::shared_ptr<const Motion> base, GenerateOptions* g) {
  const bool has_windows = options.is_object() && options.contains("regenerate");
  if (has_windows && base == nullptr)
    option_error("regenerate", "needs options.base_job (the finished job whose motion to edit)");
  g->edit_base = std::move(base);
  if (!has_windows) return;
  const Json& r = options["regenerate"];
  const auto windows_of = [&](const std::string& spec, const std::string& key) {
    try {
      return parse_edit_windows(spec, timeline, key);
    } catch (const OptionError& e) {
      option_error(e.field(), e.reason());
    }
  };
  if (r.is_string()) {
    g->regenerate = windows_of(r.get<std::string>(), "regenerate");
    return;
  }
  if (!r.is_array())
    option_error("regenerate", std::string("must be a string like \"2.5-4,1:0\" or an array, "
                                           "not ") +
                                   json_type(r));
  for (size_t i = 0; i < r.size(); ++i) {
    const std::string key = "regenerate[" + std::to_string(i) + "]";
    const Json& w = r[i];
    if (w.is_string()) {
      for (const EditWindow& e : windows_of(w.get<std::string>(), key)) g->regenerate.push_back(e);
    } else if (w.is_array() && w.size() == 2 && w[0].is_number() && w[1].is_number()) {
      const EditWindow e{w[0].get<double>(), w[1].get<double>()};
      if (!(e.start < e.end)) option_error(key, "the start must be before the end");
      g->regenerate.push_back(e);
    } else {
      option_error(key, "must be [start, end] in seconds or a string like \"2.5-4\" or \"1:0\"");
    }
  }
}

Plan plan_for_options(const Timeline& timeline, const GenerateOptions& options,
                      bool enumerate_alternatives, const GenerationLimits& limits) {
  try {
    return plan_generation({timeline}, options, limits, enumerate_alternatives).front();
  } catch (const OptionError& e) {
    option_error(e.field(), e.reason());
  } catch (const Error& e) {
    throw validation_error(e.what());
  }
}

}  // namespace stmc::server
