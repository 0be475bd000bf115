// The Timeline model helpers and its semantic validation (docs/timeline-format.md).
#include "stmc/timeline.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "core/py_text.h"
#include "stmc/error.h"
#include "timeline/timeline_messages.h"

namespace stmc {

namespace timeline {

std::string where(const Timeline& timeline, size_t interval_index) {
  const TimelineInterval& it = timeline.intervals[interval_index];
  if (!it.location.empty()) return it.location;
  std::string label = timeline.source.empty() ? std::string("timeline") : timeline.source;
  if (it.line > 0) return label + ":" + std::to_string(it.line);
  return label + ": interval " + std::to_string(interval_index);
}

std::string where_timeline(const Timeline& timeline) {
  std::string label = timeline.source.empty() ? std::string("timeline") : timeline.source;
  label += ": timeline " + std::to_string(timeline.index);
  if (!timeline.name.empty()) label += " \"" + timeline.name + "\"";
  if (timeline.first_line > 0) label += " (line " + std::to_string(timeline.first_line) + ")";
  return label + ": ";
}

std::string seconds_str(double seconds) {
  if (!std::isfinite(seconds)) return core::py_float_repr(seconds);
  return core::py_float_repr(std::round(seconds * 1e6) / 1e6);
}

std::string quoted_text(const std::string& text) {
  if (text.size() <= 40) return "\"" + text + "\"";
  size_t cut = 37;
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xc0) == 0x80) --cut;  // UTF-8
  return "\"" + text.substr(0, cut) + "...\"";
}

}  // namespace timeline

using timeline::quoted_text;
using timeline::seconds_str;
using timeline::where;

int Timeline::n_tracks() const {
  int n = static_cast<int>(track_names.size());
  for (const auto& it : intervals) n = std::max(n, it.track + 1);
  return n;
}

void assign_tracks_greedy(Timeline& tl) {
  // The greedy search is quadratic in the intervals; a timeline with more than the allowed
  // number fails validation whatever its tracks, so it stays on track 0 (100k lines: 13.7 s
  // before, linear now).
  if (tl.intervals.size() > static_cast<size_t>(kMaxPromptsPerTimeline)) {
    for (auto& it : tl.intervals) it.track = 0;
    return;
  }
  std::vector<std::vector<std::pair<double, double>>> tracks;
  for (auto& it : tl.intervals) {
    size_t t = 0;
    for (; t < tracks.size(); ++t) {
      const bool free = std::all_of(tracks[t].begin(), tracks[t].end(), [&](const auto& o) {
        return it.end <= o.first || o.second <= it.start;
      });
      if (free) break;
    }
    if (t == tracks.size()) tracks.emplace_back();
    tracks[t].emplace_back(it.start, it.end);
    it.track = static_cast<int>(t);
  }
}

int seconds_to_frame(double seconds, double fps) {
  const double v = fps * seconds;  // the reference: int(fps * float(s)), in double
  if (!(std::fabs(v) < 2.0e9)) {
    throw_invalid("time " + seconds_str(seconds) + " s is out of range (at most " +
                  seconds_str(kMaxAbsTimeSeconds) + " s)");
  }
  return static_cast<int>(v);  // truncation toward zero, like Python's int()
}

std::vector<PlanText> timeline_frame_texts(const Timeline& tl) {
  std::vector<PlanText> out;
  out.reserve(tl.intervals.size());
  for (const auto& it : tl.intervals) {
    out.push_back(PlanText{it.text, seconds_to_frame(it.start, tl.fps),
                           seconds_to_frame(it.end, tl.fps), it.bodyparts});
  }
  if (out.empty()) return out;
  int shift = out[0].start;
  for (const auto& t : out) shift = std::min(shift, t.start);
  for (auto& t : out) {
    t.start -= shift;
    t.end -= shift;
  }
  return out;
}

std::optional<BodyPart> body_part_from_name(std::string_view name) {
  for (int i = 0; i < kNumBodyParts; ++i) {
    if (name == kBodyPartNames[i]) return static_cast<BodyPart>(i);
  }
  // The reference's aliases (spec §1).
  if (name == "torso") return BodyPart::kSpine;
  if (name == "neck") return BodyPart::kHead;
  if (name == "left hand") return BodyPart::kLeftArm;
  if (name == "right hand") return BodyPart::kRightArm;
  if (name == "left leg" || name == "right leg") return BodyPart::kLegs;
  return std::nullopt;
}

std::vector<std::string> body_part_names(BodyPartSet set, bool alphabetical) {
  std::vector<std::string> names;
  for (int i = 0; i < kNumBodyParts; ++i) {
    if (has_body_part(set, static_cast<BodyPart>(i))) names.emplace_back(kBodyPartNames[i]);
  }
  if (alphabetical) std::sort(names.begin(), names.end());
  return names;
}

void validate_timeline(const Timeline& tl) {
  const std::string head = timeline::where_timeline(tl);
  if (tl.intervals.empty()) {
    throw_invalid(head +
                  "the timeline has no intervals; add lines "
                  "`text # start_seconds # end_seconds # body part [# body part ...]`");
  }
  if (!(tl.fps > 0.0 && tl.fps <= 1000.0)) {
    throw_invalid(head + "fps " + seconds_str(tl.fps) + " is not in (0, 1000]");
  }
  if (static_cast<int>(tl.intervals.size()) > kMaxPromptsPerTimeline) {
    throw_invalid(head + "the timeline has " + std::to_string(tl.intervals.size()) +
                  " intervals; at most " + std::to_string(kMaxPromptsPerTimeline) +
                  " are allowed (each is one crop of the batch); split it into several timelines");
  }
  if (tl.overlap && !(*tl.overlap >= 0.0 && *tl.overlap <= kMaxOverlapSeconds)) {
    throw_invalid(head + "overlap " + seconds_str(*tl.overlap) + " s is not in [0, " +
                  seconds_str(kMaxOverlapSeconds) + "] seconds");
  }
  double min_start = 0.0;
  double max_end = 0.0;
  for (size_t i = 0; i < tl.intervals.size(); ++i) {
    const TimelineInterval& it = tl.intervals[i];
    const std::string at = where(tl, i) + ": ";
    if (core::py_strip(it.text).empty()) {
      throw_invalid(at + "the text is empty; write what the body should do, e.g. `walk forward`");
    }
    if (it.text.size() > kMaxTextBytes) {
      throw_invalid(at + "the text is " + std::to_string(it.text.size()) + " bytes long; at most " +
                    std::to_string(kMaxTextBytes) +
                    " are allowed (the text encoder reads 77 tokens)");
    }
    if (core::find_invalid_utf8(it.text)) throw_invalid(at + "the text is not valid UTF-8");
    for (const auto& [name, v] : {std::pair{"start", it.start}, std::pair{"end", it.end}}) {
      if (!std::isfinite(v)) {
        throw_invalid(at + name + " time " + seconds_str(v) + " is not a finite number of seconds");
      }
      if (std::fabs(v) > kMaxAbsTimeSeconds) {
        throw_invalid(at + name + " time " + seconds_str(v) +
                      " s is out of range; times must be within ±" +
                      seconds_str(kMaxAbsTimeSeconds) + " s");
      }
    }
    if (it.start == it.end) {
      throw_invalid(at + "start and end are both " + seconds_str(it.start) + " s: " +
                    quoted_text(it.text) + " needs a positive duration; set end after start");
    }
    if (it.start > it.end) {
      throw_invalid(at + "start " + seconds_str(it.start) + " s is after end " +
                    seconds_str(it.end) + " s (negative duration); swap them");
    }
    if (it.bodyparts & ~kAllBodyParts) throw_invalid(at + "invalid body-part set");
    if (it.track < 0) throw_invalid(at + "track " + std::to_string(it.track) + " is negative");
    min_start = i == 0 ? it.start : std::min(min_start, it.start);
    max_end = i == 0 ? it.end : std::max(max_end, it.end);
  }
  if (max_end - min_start > kMaxTimelineSeconds) {
    throw_invalid(head + "the timeline spans " + seconds_str(max_end - min_start) + " s (from " +
                  seconds_str(min_start) + " to " + seconds_str(max_end) + " s); at most " +
                  seconds_str(kMaxTimelineSeconds) + " s are allowed");
  }
  // Constraints (docs/editing.md): inside the timeline; waypoints in time order.
  const auto check_time = [&](const std::string& loc, const char* what, double t) {
    const std::string at = (loc.empty() ? head + what : loc) + ": ";
    if (!std::isfinite(t) || t < min_start || t > max_end)
      throw_invalid(at + "time " + seconds_str(t) + " s is outside the timeline (" +
                    seconds_str(min_start) + " to " + seconds_str(max_end) + " s)");
  };
  for (const PoseKeyframe& k : tl.keyframes) {
    check_time(k.location, "keyframe", k.time);
    if (k.bodyparts & ~kAllBodyParts) throw_invalid(k.location + ": invalid body-part set");
  }
  for (size_t i = 0; i < tl.waypoints.size(); ++i) {
    const RootWaypoint& w = tl.waypoints[i];
    check_time(w.location, "waypoint", w.time);
    if (i > 0 && !(w.time > tl.waypoints[i - 1].time))
      throw_invalid((w.location.empty() ? head + "waypoint" : w.location) + ": time " +
                    seconds_str(w.time) + " s is not after the previous waypoint's (" +
                    seconds_str(tl.waypoints[i - 1].time) + " s); list them in time order");
  }

  // Time gaps, in frames as the reference sees them: a sub-interval with no active text makes
  // sinc_heuristic index an empty list (IndexError in the reference).
  const std::vector<PlanText> texts = timeline_frame_texts(tl);
  int shift_frames = seconds_to_frame(tl.intervals[0].start, tl.fps);
  for (const auto& it : tl.intervals)
    shift_frames = std::min(shift_frames, seconds_to_frame(it.start, tl.fps));
  struct Span {
    int start, end;
    size_t index;
  };
  std::vector<Span> spans;
  int max_t = 0;
  for (size_t i = 0; i < texts.size(); ++i) {
    max_t = std::max(max_t, texts[i].end);
    if (texts[i].start < texts[i].end) spans.push_back(Span{texts[i].start, texts[i].end, i});
  }
  if (max_t <= 0) {
    throw_invalid(head + "the timeline lasts less than one frame (" + seconds_str(1.0 / tl.fps) +
                  " s) once converted to frames; make it longer");
  }
  std::stable_sort(spans.begin(), spans.end(),
                   [](const Span& a, const Span& b) { return a.start < b.start; });
  int covered = 0;
  size_t last = 0;  // the interval that reaches `covered`
  for (const Span& sp : spans) {
    if (sp.start > covered) {
      const double s0 = (covered + shift_frames) / tl.fps;
      const double s1 = (sp.start + shift_frames) / tl.fps;
      std::string around;
      if (covered > 0) {
        around = " (between " + quoted_text(tl.intervals[last].text) + ", " + where(tl, last) +
                 ", and " + quoted_text(tl.intervals[sp.index].text) + ", " + where(tl, sp.index) +
                 ")";
      }
      throw_invalid(head + "no interval covers frames " + std::to_string(covered) + " to " +
                    std::to_string(sp.start) + ", " + seconds_str(s0) + " s to " + seconds_str(s1) +
                    " s" + around +
                    ": every moment needs at least one text (it becomes the base motion); "
                    "extend a neighbouring interval or add one over the gap");
    }
    if (sp.end > covered) {
      covered = sp.end;
      last = sp.index;
    }
  }
  if (covered < max_t) {
    // Only zero-frame texts reach beyond `covered`.
    throw_invalid(head + "no interval covers frames " + std::to_string(covered) + " to " +
                  std::to_string(max_t) + "; extend an interval over them");
  }
}

}  // namespace stmc
