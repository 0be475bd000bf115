// Reader and writer of the JSON timeline format (docs/timeline-format.md).
#include "timeline/timeline_json_format.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "core/json_input.h"
#include "core/py_text.h"
#include "stmc/error.h"
#include "stmc/motion.h"
#include "timeline/timeline_messages.h"
#include "timeline/timeline_text_format.h"

namespace stmc::timeline {

namespace {

using Json = nlohmann::json;
constexpr double kPi = 3.14159265358979323846;

const char* type_name(const Json& j) {
  switch (j.type()) {
    case Json::value_t::null:
      return "null";
    case Json::value_t::object:
      return "an object";
    case Json::value_t::array:
      return "an array";
    case Json::value_t::string:
      return "a string";
    case Json::value_t::boolean:
      return "a boolean";
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
    case Json::value_t::number_float:
      return "a number";
    default:
      return "an unsupported value";
  }
}

class Reader {
 public:
  explicit Reader(std::string label) : label_(std::move(label)) {}

  [[noreturn]] void fail(const std::string& path, const std::string& msg) const {
    throw_invalid(label_ + ": " + (path.empty() ? std::string() : path + ": ") + msg);
  }

  void check_keys(const Json& obj, const std::string& path,
                  std::initializer_list<const char*> allowed) const {
    for (auto it = obj.begin(); it != obj.end(); ++it) {
      const bool ok =
          std::any_of(allowed.begin(), allowed.end(), [&](const char* k) { return it.key() == k; });
      if (!ok) {
        std::string list;
        for (const char* k : allowed)
          list += std::string(list.empty() ? "" : ", ") + "\"" + k + "\"";
        fail(path, "unknown key \"" + core::excerpt(it.key(), 60) + "\"; allowed keys: " + list);
      }
    }
  }

  const Json& require(const Json& obj, const char* key, const std::string& path) const {
    const auto it = obj.find(key);
    if (it == obj.end()) fail(path, std::string("missing key \"") + key + "\"");
    return *it;
  }

  double number(const Json& j, const std::string& path, const char* what) const {
    if (!j.is_number())
      fail(path, std::string(what) + " must be a number of seconds, not " + type_name(j));
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(path, std::string(what) + " must be finite");
    return v;
  }

  std::string string(const Json& j, const std::string& path) const {
    if (!j.is_string()) fail(path, std::string("must be a string, not ") + type_name(j));
    return j.get<std::string>();
  }

  Timeline timeline(const Json& j, const std::string& base) const {
    const std::string pre = base.empty() ? std::string() : base + ".";
    if (!j.is_object())
      fail(base, std::string("a timeline must be an object, not ") + type_name(j));
    check_keys(j, base, {"name", "fps", "overlap", "tracks", "loop", "constraints"});
    Timeline tl;
    tl.source = label_;
    if (j.contains("name")) tl.name = string(j["name"], pre + "name");
    if (j.contains("fps")) {
      tl.fps = number(j["fps"], pre + "fps", "fps");
      if (tl.fps != kDefaultFps) {
        fail(pre + "fps",
             "only 20 fps is supported (the model's frame rate); times are in "
             "seconds, so remove \"fps\"");
      }
    }
    if (j.contains("overlap")) {
      const double o = number(j["overlap"], pre + "overlap", "overlap");
      if (!(o >= 0.0 && o <= kMaxOverlapSeconds)) {
        fail(pre + "overlap", "overlap " + seconds_str(o) + " s is not in [0, " +
                                  seconds_str(kMaxOverlapSeconds) + "] seconds");
      }
      tl.overlap = o;
    }
    const Json& tracks = require(j, "tracks", base);
    if (!tracks.is_array())
      fail(pre + "tracks", std::string("must be an array of tracks, not ") + type_name(tracks));
    std::vector<int> order;  // the "index" of each interval, or -1
    for (size_t t = 0; t < tracks.size(); ++t) {
      const std::string tp = pre + "tracks[" + std::to_string(t) + "]";
      const Json& track = tracks[t];
      if (!track.is_object())
        fail(tp, std::string("a track must be an object, not ") + type_name(track));
      check_keys(track, tp, {"name", "intervals"});
      tl.track_names.push_back(track.contains("name") ? string(track["name"], tp + ".name")
                                                      : std::string());
      const Json& ivs = require(track, "intervals", tp);
      if (!ivs.is_array())
        fail(tp + ".intervals", std::string("must be an array, not ") + type_name(ivs));
      for (size_t k = 0; k < ivs.size(); ++k) {
        const std::string ip = tp + ".intervals[" + std::to_string(k) + "]";
        tl.intervals.push_back(interval(ivs[k], ip, static_cast<int>(t), &order));
      }
    }
    while (!tl.track_names.empty() && tl.track_names.back().empty()) tl.track_names.pop_back();
    apply_order(tl, order, pre);
    if (j.contains("loop")) {
      if (!j["loop"].is_boolean())
        fail(pre + "loop", std::string("must be true or false, not ") + type_name(j["loop"]));
      tl.loop = j["loop"].get<bool>();
    }
    if (j.contains("constraints")) constraints(j["constraints"], pre + "constraints", tl);
    return tl;
  }

 private:
  // "constraints": {"keyframes": [...], "waypoints": [...]} (docs/timeline-format.md).
  void constraints(const Json& j, const std::string& cp, Timeline& tl) const {
    if (!j.is_object()) fail(cp, std::string("must be an object, not ") + type_name(j));
    check_keys(j, cp, {"keyframes", "waypoints"});
    const auto list = [&](const char* key) -> const Json* {
      if (!j.contains(key)) return nullptr;
      const Json& a = j[key];
      if (!a.is_array()) fail(cp + "." + key, std::string("must be an array, not ") + type_name(a));
      if (a.size() > static_cast<size_t>(kMaxConstraintsPerTimeline))
        fail(cp + "." + key,
             "more than " + std::to_string(kMaxConstraintsPerTimeline) + " entries");
      return &a;
    };
    if (const Json* ks = list("keyframes")) {
      for (size_t k = 0; k < ks->size(); ++k)
        tl.keyframes.push_back(keyframe((*ks)[k], cp + ".keyframes[" + std::to_string(k) + "]"));
    }
    if (const Json* ws = list("waypoints")) {
      for (size_t k = 0; k < ws->size(); ++k)
        tl.waypoints.push_back(waypoint((*ws)[k], cp + ".waypoints[" + std::to_string(k) + "]"));
    }
  }

  PoseKeyframe keyframe(const Json& j, const std::string& kp) const {
    if (!j.is_object()) fail(kp, std::string("a keyframe must be an object, not ") + type_name(j));
    check_keys(j, kp, {"time", "bodyparts", "motion", "frame", "rotations"});
    PoseKeyframe k;
    k.location = label_ + ": " + kp;
    k.time = number(require(j, "time", kp), kp + ".time", "time");
    if (j.contains("bodyparts")) k.bodyparts = bodyparts(j["bodyparts"], kp + ".bodyparts");
    const bool has_motion = j.contains("motion"), has_rot = j.contains("rotations");
    if (has_motion == has_rot)
      fail(kp,
           "give the pose either as \"motion\" (a motion file, with \"frame\") or as "
           "\"rotations\" ([22][3] axis-angle), not both or neither");
    if (has_motion) {
      k.motion = string(j["motion"], kp + ".motion");
      if (k.motion.empty()) fail(kp + ".motion", "the motion file path is empty");
      if (j.contains("frame")) {
        const Json& f = j["frame"];
        if (!f.is_number_integer() || f.get<int64_t>() < 0 || f.get<int64_t>() > kMaxMotionFrames)
          fail(kp + ".frame", "must be a non-negative integer (0-based frame of the motion file)");
        k.frame = static_cast<int>(f.get<int64_t>());
      }
    } else {
      if (j.contains("frame")) fail(kp + ".frame", "\"frame\" goes with \"motion\"");
      const Json& r = j["rotations"];
      if (!r.is_array() || r.size() != static_cast<size_t>(kNumBodyJoints))
        fail(kp + ".rotations", "must be 22 [x, y, z] axis-angle rotations (rad), SMPL order");
      for (size_t b = 0; b < r.size(); ++b) {
        const std::string rp = kp + ".rotations[" + std::to_string(b) + "]";
        if (!r[b].is_array() || r[b].size() != 3) fail(rp, "must be [x, y, z] (rad)");
        for (size_t c = 0; c < 3; ++c) {
          const double v = number(r[b][c], rp + "[" + std::to_string(c) + "]", "an angle");
          if (std::fabs(v) > 100.0) fail(rp, "an axis-angle component is beyond 100 rad");
          k.rotations.push_back(v);
        }
      }
    }
    return k;
  }

  RootWaypoint waypoint(const Json& j, const std::string& wp) const {
    if (!j.is_object()) fail(wp, std::string("a waypoint must be an object, not ") + type_name(j));
    check_keys(j, wp, {"time", "x", "y", "heading"});
    RootWaypoint w;
    w.location = label_ + ": " + wp;
    w.time = number(require(j, "time", wp), wp + ".time", "time");
    for (const auto& [key, dst] : {std::pair{"x", &w.x}, std::pair{"y", &w.y}}) {
      const Json& v = require(j, key, wp);
      if (!v.is_number())
        fail(wp + "." + key, std::string("must be a number of metres, not ") + type_name(v));
      *dst = v.get<double>();
      if (!std::isfinite(*dst) || std::fabs(*dst) > kMaxMotionCoordinate)
        fail(wp + "." + key, "must be a finite number of metres");
    }
    if (j.contains("heading")) {
      const Json& h = j["heading"];
      if (!h.is_number() || !std::isfinite(h.get<double>()) || std::fabs(h.get<double>()) > 1e4)
        fail(wp + ".heading", "must be a number of degrees (0: facing +Y, counter-clockwise)");
      w.heading = kPi + h.get<double>() * kPi / 180.0;
    }
    return w;
  }

  BodyPartSet bodyparts(const Json& bps, const std::string& path) const {
    if (!bps.is_array())
      fail(path, std::string("must be an array of names, not ") + type_name(bps));
    BodyPartSet out = 0;
    for (size_t b = 0; b < bps.size(); ++b) {
      const std::string bp_path = path + "[" + std::to_string(b) + "]";
      const std::string name = string(bps[b], bp_path);
      const auto bp = body_part_from_name(name);
      if (!bp) fail(bp_path, unknown_body_part_message(name));
      out |= body_part_bit(*bp);
    }
    return out;
  }

  TimelineInterval interval(const Json& j, const std::string& ip, int track,
                            std::vector<int>* order) const {
    if (!j.is_object()) fail(ip, std::string("an interval must be an object, not ") + type_name(j));
    check_keys(j, ip, {"text", "start", "end", "bodyparts", "index", "locked"});
    TimelineInterval it;
    it.text = std::string(core::py_strip(string(require(j, "text", ip), ip + ".text")));
    if (it.text.empty()) fail(ip + ".text", "the text is empty; write what the body should do");
    it.start = number(require(j, "start", ip), ip + ".start", "start");
    it.end = number(require(j, "end", ip), ip + ".end", "end");
    if (j.contains("bodyparts")) {
      const Json& bps = j["bodyparts"];
      if (!bps.is_array())
        fail(ip + ".bodyparts", std::string("must be an array of names, not ") + type_name(bps));
      for (size_t b = 0; b < bps.size(); ++b) {
        const std::string bp_path = ip + ".bodyparts[" + std::to_string(b) + "]";
        const std::string name = string(bps[b], bp_path);
        const auto bp = body_part_from_name(name);
        if (!bp) fail(bp_path, unknown_body_part_message(name));
        it.bodyparts |= body_part_bit(*bp);
      }
    }
    int index = -1;
    if (j.contains("index")) {
      const Json& ix = j["index"];
      if (!ix.is_number_integer() || ix.get<int64_t>() < 0) {
        fail(ip + ".index",
             "must be a non-negative integer (the interval's position in file order)");
      }
      index = static_cast<int>(std::min<int64_t>(ix.get<int64_t>(), 1 << 30));
    }
    // The web editor's lock on a strip (docs/web.md): kept in its exported JSON, read and
    // checked here, with no effect on generation.
    if (j.contains("locked") && !j["locked"].is_boolean())
      fail(ip + ".locked", std::string("must be true or false, not ") + type_name(j["locked"]));
    order->push_back(index);
    it.track = track;
    it.location = label_ + ": " + ip;
    return it;
  }

  // "index" (all or none) gives the file order; otherwise the order is track by track.
  void apply_order(Timeline& tl, const std::vector<int>& order, const std::string& pre) const {
    const size_t n_indexed = static_cast<size_t>(
        std::count_if(order.begin(), order.end(), [](int v) { return v >= 0; }));
    if (n_indexed == 0) return;
    if (n_indexed != order.size()) {
      fail(pre + "tracks", "some intervals have \"index\" and some do not; give it to all or none");
    }
    std::vector<TimelineInterval> sorted(order.size());
    std::vector<bool> seen(order.size(), false);
    for (size_t k = 0; k < order.size(); ++k) {
      const size_t ix = static_cast<size_t>(order[k]);
      if (ix >= order.size() || seen[ix]) {
        fail(tl.intervals[k].location.substr(label_.size() + 2) + ".index",
             "the indices must be 0.." + std::to_string(order.size() - 1) + ", each used once");
      }
      seen[ix] = true;
      sorted[ix] = std::move(tl.intervals[k]);
    }
    tl.intervals = std::move(sorted);
  }

  std::string label_;
};

// 1-based line and column of a byte offset.
std::pair<size_t, size_t> line_col(std::string_view s, size_t offset) {
  size_t line = 1;
  size_t col = 1;
  for (size_t i = 0; i < offset && i < s.size(); ++i) {
    if (s[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return {line, col};
}

}  // namespace

std::vector<Timeline> parse_json_timelines(std::string_view content, const std::string& label) {
  if (auto bad = core::find_invalid_utf8(content)) {
    const auto [line, col] = line_col(content, *bad);
    throw_invalid(label + ":" + std::to_string(line) + ": invalid UTF-8 at byte " +
                  std::to_string(col) + " of the line (file offset " + std::to_string(*bad) +
                  "); save the file as UTF-8");
  }
  Json doc;
  if (const auto bad = core::parse_json_input(content, doc)) {
    if (bad->byte == std::string::npos)
      throw_invalid(label + ": " + (bad->path.empty() ? "" : bad->path + ": ") + bad->message);
    const auto [line, col] = line_col(content, bad->byte);
    throw_invalid(label + ":" + std::to_string(line) + ":" + std::to_string(col) +
                  ": invalid JSON: " + bad->message);
  }
  Reader reader(label);
  std::vector<Timeline> out;
  const auto add_list = [&](const Json& arr, const std::string& path) {
    if (arr.size() > static_cast<size_t>(kMaxTimelinesPerFile)) {
      reader.fail(
          path, "more than " + std::to_string(kMaxTimelinesPerFile) + " timelines; split the file");
    }
    for (size_t i = 0; i < arr.size(); ++i) {
      out.push_back(reader.timeline(arr[i], path + "[" + std::to_string(i) + "]"));
      out.back().index = static_cast<int>(i);
    }
  };
  if (doc.is_array()) {
    add_list(doc, "");
  } else if (doc.is_object() && doc.contains("timelines")) {
    reader.check_keys(doc, "", {"timelines"});
    if (!doc["timelines"].is_array()) reader.fail("timelines", "must be an array of timelines");
    add_list(doc["timelines"], "timelines");
  } else if (doc.is_object()) {
    out.push_back(reader.timeline(doc, ""));
  } else {
    reader.fail(
        "", std::string("expected a timeline object, {\"timelines\": [...]} or an array, not ") +
                type_name(doc));
  }
  return out;
}

}  // namespace stmc::timeline

namespace stmc {

std::string write_timelines_json(const std::vector<Timeline>& timelines) {
  using OJson = nlohmann::ordered_json;
  const auto one = [](const Timeline& tl) {
    OJson j = OJson::object();
    if (!tl.name.empty()) j["name"] = tl.name;
    if (tl.fps != kDefaultFps) j["fps"] = tl.fps;
    if (tl.overlap) j["overlap"] = *tl.overlap;
    const int n_tracks = std::max(tl.n_tracks(), 1);
    // File order is track by track unless some interval comes before one of a lower track.
    bool track_major = true;
    for (size_t i = 1; i < tl.intervals.size(); ++i) {
      if (tl.intervals[i].track < tl.intervals[i - 1].track) track_major = false;
    }
    OJson tracks = OJson::array();
    for (int t = 0; t < n_tracks; ++t) {
      OJson track = OJson::object();
      if (t < static_cast<int>(tl.track_names.size()) && !tl.track_names[t].empty()) {
        track["name"] = tl.track_names[t];
      }
      OJson ivs = OJson::array();
      for (size_t i = 0; i < tl.intervals.size(); ++i) {
        const TimelineInterval& it = tl.intervals[i];
        if (it.track != t) continue;
        OJson iv = OJson::object();
        iv["text"] = it.text;
        iv["start"] = it.start;
        iv["end"] = it.end;
        iv["bodyparts"] = body_part_names(it.bodyparts);
        if (!track_major) iv["index"] = i;
        ivs.push_back(std::move(iv));
      }
      track["intervals"] = std::move(ivs);
      tracks.push_back(std::move(track));
    }
    j["tracks"] = std::move(tracks);
    if (tl.loop) j["loop"] = true;
    if (!tl.keyframes.empty() || !tl.waypoints.empty()) {
      OJson c = OJson::object();
      if (!tl.keyframes.empty()) {
        c["keyframes"] = OJson::array();
        for (const PoseKeyframe& k : tl.keyframes) {
          OJson o = OJson::object();
          o["time"] = k.time;
          if (k.bodyparts != 0) o["bodyparts"] = body_part_names(k.bodyparts);
          if (!k.motion.empty()) {
            o["motion"] = k.motion;
            o["frame"] = k.frame;
          } else {
            OJson r = OJson::array();
            for (size_t b = 0; b + 2 < k.rotations.size(); b += 3)
              r.push_back({k.rotations[b], k.rotations[b + 1], k.rotations[b + 2]});
            o["rotations"] = std::move(r);
          }
          c["keyframes"].push_back(std::move(o));
        }
      }
      if (!tl.waypoints.empty()) {
        c["waypoints"] = OJson::array();
        for (const RootWaypoint& w : tl.waypoints) {
          OJson o = {{"time", w.time}, {"x", w.x}, {"y", w.y}};
          if (w.heading)
            o["heading"] = (*w.heading - 3.14159265358979323846) * 180.0 / 3.14159265358979323846;
          c["waypoints"].push_back(std::move(o));
        }
      }
      j["constraints"] = std::move(c);
    }
    return j;
  };
  OJson doc;
  if (timelines.size() == 1) {
    doc = one(timelines[0]);
  } else {
    doc = OJson::object();
    doc["timelines"] = OJson::array();
    for (const auto& tl : timelines) doc["timelines"].push_back(one(tl));
  }
  return doc.dump(2) + "\n";
}

}  // namespace stmc
