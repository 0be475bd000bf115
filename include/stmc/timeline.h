// The multi-track timeline a user writes: text prompts, each with a start and end in seconds, the
// body parts it drives, and a track (row in the editor). Two file formats read into it: the
// reference's text format (spec §1) and our JSON format (docs/timeline-format.md).
// Interval order matters: it is the reference's "file order", which breaks SINC-heuristic
// conflicts (spec §2), so it is kept exactly as read.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "stmc/body_parts.h"
#include "stmc/plan.h"

namespace stmc {

// Limits the reference does not have but a service needs (docs/timeline-format.md).
inline constexpr double kMaxTimelineSeconds = 600.0;   // max end - min start
inline constexpr double kMaxAbsTimeSeconds = 86400.0;  // any start/end value
inline constexpr int kMaxPromptsPerTimeline = 64;      // texts = text crops in the batch
inline constexpr int kMaxTimelinesPerFile = 10000;
inline constexpr size_t kMaxTextBytes = 1000;  // CLIP reads 77 tokens anyway
inline constexpr double kMaxOverlapSeconds = 5.0;
inline constexpr size_t kMaxTimelineFileBytes = size_t(64) << 20;  // 64 MiB (docs/reliability.md)
inline constexpr double kDefaultFps = 20.0;
inline constexpr double kDefaultOverlapSeconds = 0.5;

struct TimelineInterval {
  std::string text;
  double start = 0.0;  // seconds
  double end = 0.0;    // seconds
  BodyPartSet bodyparts = 0;
  int track = 0;  // 0-based row
  // For messages: the 1-based source line (text format; 0 if none) and a printable location,
  // e.g. "walk.txt:3" or "walk.json: tracks[1].intervals[0]".
  int line = 0;
  std::string location;
};

// Constraints of a timeline (JSON "constraints", docs/timeline-format.md; docs/editing.md).
// Times are seconds on the timeline, like the intervals'.
struct PoseKeyframe {
  double time = 0.0;
  BodyPartSet bodyparts = 0;  // the parts that take the pose; 0 = the whole body
  // The pose: frame `frame` of the motion file `motion` (a path, resolved against the timeline
  // file's folder when read from a file), or `rotations`: [22 x 3] SMPL axis-angle (rad),
  // joint 0 the global orientation (its heading is ignored), posed on the default skeleton.
  std::string motion;
  int frame = 0;
  std::vector<double> rotations;
  std::string location;  // for messages, e.g. "walk.json: constraints.keyframes[0]"
};
struct RootWaypoint {
  double time = 0.0;
  double x = 0.0, y = 0.0;        // m: the pelvis on the ground plane (Z-up, the motion's frame)
  std::optional<double> heading;  // rad, the representation's heading (π: facing +Y, the start)
  std::string location;
};
inline constexpr double kMaxWaypointSpeed = 10.0;       // m/s between consecutive waypoints
inline constexpr int kMaxConstraintsPerTimeline = 256;  // keyframes, and waypoints, each

struct Timeline {
  std::string name;    // optional (JSON "name"; empty for text files)
  std::string source;  // label of the file it was read from, for messages and plans
  int index = 0;       // position in its file (0-based), for messages
  int first_line = 0;  // line of its first interval (text format), for messages
  double fps = kDefaultFps;
  std::optional<double> overlap;            // seconds, when the file sets it (JSON only)
  std::vector<std::string> track_names;     // optional names; may be shorter than the track count
  std::vector<TimelineInterval> intervals;  // file order
  bool loop = false;                        // JSON "loop": the end joins the start
  std::vector<PoseKeyframe> keyframes;      // JSON "constraints.keyframes"
  std::vector<RootWaypoint> waypoints;      // JSON "constraints.waypoints", in time order

  int n_tracks() const;
  bool has_constraints() const { return loop || !keyframes.empty() || !waypoints.empty(); }
};

enum class TimelineFormat { kAuto, kText, kJson };

// Parses every timeline in `content`. kAuto: JSON when the first non-space character is '{' or
// '[', else the text format. `label` names the source in messages (usually the path).
// Syntax errors throw Error(kInvalidInput) naming label, line/JSON path, field and a fix.
// An empty text file gives an empty vector (the reference fails later, in process_timelines);
// build_plans() rejects an empty list.
std::vector<Timeline> parse_timelines(std::string_view content, const std::string& label,
                                      TimelineFormat format = TimelineFormat::kAuto);
// Reads the file; kAuto also looks at the extension (.json / anything else).
std::vector<Timeline> read_timelines_file(const std::string& path,
                                          TimelineFormat format = TimelineFormat::kAuto);

struct TextWriteOptions {
  // Write times as int(x*100)/100, as the reference's mtt/sampling_timelines.py does. Off by
  // default: it is lossy (9.62 -> 9.61); mtt/create_baselines.py writes str(float(x)).
  bool truncate_to_centiseconds = false;
};
// The reference writer format: one line per interval,
// " # ".join([text, str(float(start)), str(float(end))] + sorted(bodyparts)), a blank line after
// each timeline. Tracks, names and overlap are not representable and are dropped.
std::string write_timelines_text(const std::vector<Timeline>& timelines,
                                 const TextWriteOptions& options = {});
// One timeline: a JSON object; several: {"timelines": [...]}. Pretty-printed, ends with '\n'.
std::string write_timelines_json(const std::vector<Timeline>& timelines);
// Writes atomically; format from the extension when kAuto (.json -> JSON, else text).
void write_timelines_file(const std::string& path, const std::vector<Timeline>& timelines,
                          TimelineFormat format = TimelineFormat::kAuto);

// Semantic checks done before any planning (docs/timeline-format.md "Validation"): non-empty,
// limits, finite times, start < end, text present, no time gap. Throws Error(kInvalidInput)
// naming the interval. Checks that need the body-part assignment happen in build_plan().
void validate_timeline(const Timeline& timeline);

// Track assignment for files without tracks: intervals in file order each go to the first track
// whose intervals do not overlap it ([start, end) in seconds, touching is fine). A timeline of
// more than kMaxPromptsPerTimeline intervals (which validation rejects) is left on track 0.
void assign_tracks_greedy(Timeline& timeline);

// The reference's frame conversion: int(fps * seconds) (truncation toward zero, in double).
int seconds_to_frame(double seconds, double fps);
// The texts in frames after the shift that makes the minimum start 0 (read_timelines with
// start_at_zero=True): what the reference's process_timeline receives.
std::vector<PlanText> timeline_frame_texts(const Timeline& timeline);

// Canonical body part for a name or an alias (torso, neck, left/right hand, left/right leg);
// case-sensitive like the reference.
std::optional<BodyPart> body_part_from_name(std::string_view name);
// Body-part names of a set: in BodyPart order, or sorted alphabetically (the text writer's order).
std::vector<std::string> body_part_names(BodyPartSet set, bool alphabetical = false);

// Baseline timelines (spec §3 "Baselines", mtt/create_baselines.py):
// One Text: a single interval [0, min(span, 9.8 s)] with the text
// "T0 and then T1 ... while U0 while U1 ..." (track-0 texts in time order joined by
// " and then ", then the texts of the other tracks, in file order, each after " while "),
// and the union of all body parts.
Timeline make_onetext(const Timeline& timeline);
// Single track (DiffCollage): one interval per unique sub-interval (cut at every start/end, in
// seconds), the active texts in file order joined with " while ", the union of their parts.
Timeline make_singletrack(const Timeline& timeline);

}  // namespace stmc
