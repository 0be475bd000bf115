#include "timeline/plan_json.h"

#include "stmc/error.h"

namespace stmc::timeline {

namespace {

using OJson = nlohmann::ordered_json;
using Json = nlohmann::json;

OJson span_json(const FrameSpan& s) {
  return OJson::array({s.start, s.end});
}

OJson spans_json(const std::vector<FrameSpan>& v) {
  OJson a = OJson::array();
  for (const auto& s : v) a.push_back(span_json(s));
  return a;
}

OJson bp_segments_json(const PerBodyPart<std::vector<BpSegment>>& m) {
  OJson o = OJson::object();
  for (int bp = 0; bp < kNumBodyParts; ++bp) {
    OJson a = OJson::array();
    for (const auto& s : m[bp]) a.push_back(OJson::array({s.text_index, s.span.start, s.span.end}));
    o[std::string(kBodyPartNames[bp])] = std::move(a);
  }
  return o;
}

OJson crops_json(const PerBodyPart<std::vector<CropInfo>>& m) {
  OJson o = OJson::object();
  for (int bp = 0; bp < kNumBodyParts; ++bp) {
    OJson a = OJson::array();
    for (const auto& c : m[bp])
      a.push_back(OJson::array({c.index, c.out.start, c.out.end, c.crop.start, c.crop.end}));
    o[std::string(kBodyPartNames[bp])] = std::move(a);
  }
  return o;
}

OJson core_json(const Plan& p, OJson o) {
  o["overlap_frames"] = p.overlap_frames;
  o["overlap_left"] = p.overlap_left;
  o["overlap_right"] = p.overlap_right;
  o["extend"] = p.extend;
  o["uncond"] = p.uncond;
  o["max_t"] = p.max_t;
  OJson orig = OJson::array();
  for (const auto& t : p.original) {
    OJson bps = OJson::array();
    for (int bp = 0; bp < kNumBodyParts; ++bp) {
      if (has_body_part(t.bodyparts, static_cast<BodyPart>(bp)))
        bps.push_back(std::string(kBodyPartNames[bp]));
    }
    orig.push_back(OJson{{"text", t.text}, {"start", t.start}, {"end", t.end}, {"bodyparts", bps}});
  }
  o["original"] = std::move(orig);
  o["extended"] = spans_json(p.extended);
  o["original_bp_timeline"] = bp_segments_json(p.original_bp_timeline);
  o["bp_timeline"] = bp_segments_json(p.bp_timeline);
  o["bp_info"] = crops_json(p.bp_info);
  o["bp_trans_info"] = crops_json(p.bp_trans_info);
  o["bp_trans_info_lerp"] = crops_json(p.bp_trans_info_lerp);
  o["trans_intervals"] = spans_json(p.trans_intervals);
  o["all_intervals"] = spans_json(p.all_intervals);
  o["texts"] = p.texts;
  o["lengths"] = p.lengths;
  o["n_uncond"] = p.n_uncond;
  // Only where long texts were cut (not in the golden schema: the reference never cuts).
  if (!p.text_source.empty()) {
    o["max_text_frames"] = p.max_text_frames;
    o["text_source"] = p.text_source;
  }
  return o;
}

// --- reading ---

[[noreturn]] void bad(const std::string& key, const std::string& what) {
  throw Error(ErrorCode::kFormat, "plan JSON: " + key + ": " + what);
}

const Json& at(const Json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end()) bad(key, "missing");
  return *it;
}

int get_int(const Json& j, const std::string& key) {
  if (!j.is_number_integer()) bad(key, "expected an integer");
  return j.get<int>();
}

std::vector<int> int_list(const Json& j, const std::string& key, size_t n = 0) {
  if (!j.is_array() || (n != 0 && j.size() != n))
    bad(key, "expected an array of " + (n ? std::to_string(n) + " " : std::string()) + "integers");
  std::vector<int> out;
  for (size_t i = 0; i < j.size(); ++i)
    out.push_back(get_int(j[i], key + "[" + std::to_string(i) + "]"));
  return out;
}

FrameSpan span_of(const Json& j, const std::string& key) {
  const auto v = int_list(j, key, 2);
  return FrameSpan{v[0], v[1]};
}

std::vector<FrameSpan> spans_of(const Json& j, const std::string& key) {
  if (!j.is_array()) bad(key, "expected an array");
  std::vector<FrameSpan> out;
  for (size_t i = 0; i < j.size(); ++i)
    out.push_back(span_of(j[i], key + "[" + std::to_string(i) + "]"));
  return out;
}

template <typename F>
void per_bp(const Json& j, const std::string& key, F f) {
  if (!j.is_object()) bad(key, "expected an object keyed by body part");
  for (int bp = 0; bp < kNumBodyParts; ++bp) {
    const std::string name(kBodyPartNames[bp]);
    const auto it = j.find(name);
    if (it == j.end()) bad(key, "missing body part \"" + name + "\"");
    if (!it->is_array()) bad(key + "." + name, "expected an array");
    for (size_t i = 0; i < it->size(); ++i)
      f(bp, (*it)[i], key + "." + name + "[" + std::to_string(i) + "]");
  }
}

Plan core_from_json(const Json& j) {
  if (!j.is_object()) bad("plan", "expected an object");
  Plan p;
  p.overlap_frames = get_int(at(j, "overlap_frames"), "overlap_frames");
  p.overlap_left = get_int(at(j, "overlap_left"), "overlap_left");
  p.overlap_right = get_int(at(j, "overlap_right"), "overlap_right");
  if (!at(j, "extend").is_boolean() || !at(j, "uncond").is_boolean())
    bad("extend/uncond", "expected booleans");
  p.extend = j["extend"].get<bool>();
  p.uncond = j["uncond"].get<bool>();
  p.max_t = get_int(at(j, "max_t"), "max_t");
  const Json& orig = at(j, "original");
  if (!orig.is_array()) bad("original", "expected an array");
  for (size_t i = 0; i < orig.size(); ++i) {
    const std::string key = "original[" + std::to_string(i) + "]";
    const Json& t = orig[i];
    if (!t.is_object() || !at(t, "text").is_string() || !at(t, "bodyparts").is_array())
      bad(key, "expected {text, start, end, bodyparts}");
    PlanText pt;
    pt.text = t["text"].get<std::string>();
    pt.start = get_int(at(t, "start"), key + ".start");
    pt.end = get_int(at(t, "end"), key + ".end");
    for (const auto& name : t["bodyparts"]) {
      bool found = false;
      for (int bp = 0; bp < kNumBodyParts && name.is_string(); ++bp) {
        if (name.get<std::string>() == kBodyPartNames[bp]) {
          pt.bodyparts |= body_part_bit(static_cast<BodyPart>(bp));
          found = true;
        }
      }
      if (!found) bad(key + ".bodyparts", "unknown body part " + name.dump());
    }
    p.original.push_back(std::move(pt));
  }
  p.extended = spans_of(at(j, "extended"), "extended");
  const auto segs = [&](const char* key, PerBodyPart<std::vector<BpSegment>>& m) {
    per_bp(at(j, key), key, [&](int bp, const Json& e, const std::string& k) {
      const auto v = int_list(e, k, 3);
      m[bp].push_back(BpSegment{v[0], FrameSpan{v[1], v[2]}});
    });
  };
  const auto crops = [&](const char* key, PerBodyPart<std::vector<CropInfo>>& m) {
    per_bp(at(j, key), key, [&](int bp, const Json& e, const std::string& k) {
      const auto v = int_list(e, k, 5);
      m[bp].push_back(CropInfo{v[0], FrameSpan{v[1], v[2]}, FrameSpan{v[3], v[4]}});
    });
  };
  segs("original_bp_timeline", p.original_bp_timeline);
  segs("bp_timeline", p.bp_timeline);
  crops("bp_info", p.bp_info);
  crops("bp_trans_info", p.bp_trans_info);
  crops("bp_trans_info_lerp", p.bp_trans_info_lerp);
  p.trans_intervals = spans_of(at(j, "trans_intervals"), "trans_intervals");
  p.all_intervals = spans_of(at(j, "all_intervals"), "all_intervals");
  const Json& texts = at(j, "texts");
  if (!texts.is_array()) bad("texts", "expected an array of strings");
  for (const auto& t : texts) {
    if (!t.is_string()) bad("texts", "expected strings");
    p.texts.push_back(t.get<std::string>());
  }
  p.lengths = int_list(at(j, "lengths"), "lengths");
  p.n_uncond = get_int(at(j, "n_uncond"), "n_uncond");
  if (j.contains("text_source")) {
    p.max_text_frames = get_int(at(j, "max_text_frames"), "max_text_frames");
    p.text_source = int_list(j["text_source"], "text_source", p.original.size());
  }
  return p;
}

}  // namespace

nlohmann::ordered_json plan_to_json(const Plan& p) {
  OJson o = OJson::object();
  if (!p.id_label.empty()) {
    o["id"] = p.id_label;
  } else {
    o["id"] = p.id;
  }
  o["source"] = p.source;
  o = core_json(p, std::move(o));
  o["tie"] = p.tie;
  if (p.tie) {
    OJson sites = OJson::array();
    for (const auto& s : p.tie_sites) {
      sites.push_back(OJson{{"subinterval", span_json(s.subinterval)},
                            {"subinterval_index", s.subinterval_index},
                            {"branch", s.legs_branch ? "legs" : "no-legs"},
                            {"candidates", s.candidates},
                            {"chosen", s.chosen}});
    }
    o["tie_sites"] = std::move(sites);
    OJson alts = OJson::array();
    for (const auto& a : p.alternatives) {
      alts.push_back(OJson{{"bases", a.bases}, {"plan", core_json(a.plan, OJson::object())}});
    }
    o["alternatives"] = std::move(alts);
  }
  return o;
}

Plan plan_from_json(const nlohmann::json& j) {
  Plan p = core_from_json(j);
  if (j.contains("id")) {
    if (j["id"].is_string()) {
      p.id_label = j["id"].get<std::string>();
    } else {
      p.id = get_int(j["id"], "id");
    }
  }
  if (j.contains("source") && j["source"].is_string()) p.source = j["source"].get<std::string>();
  if (j.contains("tie")) {
    if (!j["tie"].is_boolean()) bad("tie", "expected a boolean");
    p.tie = j["tie"].get<bool>();
  }
  if (j.contains("tie_sites")) {
    const Json& sites = j["tie_sites"];
    if (!sites.is_array()) bad("tie_sites", "expected an array");
    for (size_t i = 0; i < sites.size(); ++i) {
      const std::string key = "tie_sites[" + std::to_string(i) + "]";
      const Json& s = sites[i];
      if (!s.is_object()) bad(key, "expected an object");
      TieSite t;
      t.subinterval = span_of(at(s, "subinterval"), key + ".subinterval");
      t.subinterval_index = get_int(at(s, "subinterval_index"), key + ".subinterval_index");
      if (!at(s, "branch").is_string()) bad(key + ".branch", "expected \"legs\" or \"no-legs\"");
      t.legs_branch = s["branch"].get<std::string>() == "legs";
      t.candidates = int_list(at(s, "candidates"), key + ".candidates");
      const char* chosen_key = s.contains("chosen") ? "chosen" : "chosen_seed1234";
      t.chosen = get_int(at(s, chosen_key), key + "." + chosen_key);
      p.tie_sites.push_back(std::move(t));
    }
  }
  if (j.contains("alternatives")) {
    const Json& alts = j["alternatives"];
    if (!alts.is_array()) bad("alternatives", "expected an array");
    for (size_t i = 0; i < alts.size(); ++i) {
      const std::string key = "alternatives[" + std::to_string(i) + "]";
      PlanAlternative a;
      a.bases = int_list(at(alts[i], "bases"), key + ".bases");
      a.plan = core_from_json(at(alts[i], "plan"));
      p.alternatives.push_back(std::move(a));
    }
  }
  return p;
}

std::string plans_to_json_text(const std::vector<Plan>& plans) {
  std::string out = "[\n";
  for (size_t i = 0; i < plans.size(); ++i) {
    out += plan_to_json(plans[i]).dump();
    out += i + 1 < plans.size() ? ",\n" : "\n";
  }
  return out + "]\n";
}

}  // namespace stmc::timeline
