// The rules of a timeline's constraints for a request (include/stmc/engine.h check_constraints),
// torch-free, so that a server refuses a bad keyframe or waypoint when the job is submitted,
// not when its worker reaches it. The engine resolves the constraints after these checks
// (src/engine/constraints.cpp).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "generation/request_text.h"
#include "stmc/engine.h"
#include "stmc/error.h"

namespace stmc {

void check_constraints(const Timeline& tl, int max_t, double fps, const GenerateOptions& o,
                       const std::vector<FrameSpan>& spans) {
  const bool sinc = o.mode == GenerationMode::kSinc || o.mode == GenerationMode::kSincLerp;
  if (sinc && (tl.loop || !tl.waypoints.empty()))
    throw_invalid((tl.source.empty() ? std::string() : tl.source + ": ") +
                  "loops and waypoints need mode stmc, onetext or singletrack (not " +
                  (o.mode == GenerationMode::kSinc ? "sinc" : "sinc-lerp") + ")");
  const double t0 = generation::timeline_start(tl);
  const double duration = max_t / fps;
  const auto frame_of = [&](double seconds) { return seconds_to_frame(seconds - t0, fps); };
  const bool edit = o.edit_base != nullptr;
  const auto inside_spans = [&](int f) {
    for (const FrameSpan& s : spans)
      if (f >= s.start && f < s.end) return true;
    return false;
  };
  const std::string outside_windows =
      " s is outside the regenerated windows (the base motion is kept there)";

  std::vector<std::pair<int, std::string>> keyframe_frames;
  for (const PoseKeyframe& k : tl.keyframes) {
    const std::string at = (k.location.empty() ? std::string("keyframe") : k.location) + ": ";
    const int frame = std::isfinite(k.time) ? frame_of(k.time) : -1;
    if (frame < 0 || frame >= max_t)
      throw_invalid(at + "time " + generation::number_text(k.time) +
                    " s is outside the timeline (" + generation::number_text(t0) + " to " +
                    generation::number_text(t0 + duration) + " s)");
    if (edit && !inside_spans(frame))
      throw_invalid(at + "time " + generation::number_text(k.time) + outside_windows);
    if (k.motion.empty() && k.rotations.size() != static_cast<size_t>(kNumBodyJoints) * 3)
      throw_invalid(at + "give the pose as \"motion\" (+ \"frame\") or as \"rotations\" [22][3]");
    for (const auto& [other_frame, other] : keyframe_frames)
      if (other_frame == frame)
        throw_invalid(at + "another keyframe (" + other + ") is at the same frame " +
                      std::to_string(frame) + "; merge them or move one");
    keyframe_frames.emplace_back(frame, k.location);
  }

  // The first waypoint is reached from the start: the base's first pelvis position for an
  // edit, else the origin (a generated motion starts there).
  double prev_t = t0, prev_x = 0, prev_y = 0;
  if (edit && !o.edit_base->joints.empty())
    prev_x = o.edit_base->joints[0], prev_y = o.edit_base->joints[1];
  std::string prev = "the start";
  int prev_frame = -1;
  for (const RootWaypoint& w : tl.waypoints) {
    const std::string at = (w.location.empty() ? std::string("waypoint") : w.location) + ": ";
    const int frame = std::isfinite(w.time) ? frame_of(w.time) : -1;
    if (frame < 1 || frame >= max_t)
      throw_invalid(at + "time " + generation::number_text(w.time) +
                    " s must be after the first frame and " + "inside the timeline (" +
                    generation::number_text(t0) + " to " + generation::number_text(t0 + duration) +
                    " s)");
    if (edit && !inside_spans(frame))
      throw_invalid(at + "time " + generation::number_text(w.time) + outside_windows);
    if (prev_frame >= 0 && frame <= prev_frame)
      throw_invalid(at + "waypoints must be in time order, one per frame (" + prev +
                    " is at the same or a later frame)");
    const double dt = w.time - prev_t;
    const double speed = std::hypot(w.x - prev_x, w.y - prev_y) / std::max(dt, 1e-9);
    if (speed > kMaxWaypointSpeed)
      throw_invalid(at + "reaching it from " + prev + " takes " + generation::number_text(speed) +
                    " m/s; at most " + generation::number_text(kMaxWaypointSpeed) +
                    " m/s is allowed (move it closer or later)");
    prev_t = w.time, prev_x = w.x, prev_y = w.y, prev_frame = frame;
    prev = w.location.empty() ? "the previous waypoint" : w.location;
  }
}

}  // namespace stmc
