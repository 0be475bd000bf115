// Where the timeline under the skeleton goes (the paper's perceptual-study layout): one row
// per track, each interval a strip from its start to its end, a time axis below, a playhead at
// the frame shown. Pure geometry (no drawing), so tests check it directly.
#pragma once

#include <vector>

#include "render/camera.h"
#include "stmc/timeline.h"

namespace stmc::render {

struct StripBox {
  int interval = 0;  // index in Timeline::intervals
  int track = 0;
  Rect rect;  // pixels
};

class TimelineLayout {
 public:
  // `area`: the pixels given to the timeline (tracks + axis). The time range shown is
  // [min start, max(max end, min start + motion_s)]: a motion longer than its timeline still
  // gets a playhead at every frame.
  TimelineLayout(const Timeline& timeline, const Rect& area, double motion_s);

  // Timeline seconds -> pixel column, linear over the tracks' width (clamped to it).
  double x_of_time(double t_s) const;
  // The timeline second shown at motion frame `frame` of a motion at `fps`: generated motions
  // start at the timeline's earliest start (reference: start_at_zero).
  double time_of_frame(double frame, double fps) const { return t0_ + frame / fps; }
  // True when interval `i` is playing at timeline second t: start <= t < end.
  bool active(int interval, double t_s) const;

  const std::vector<StripBox>& strips() const { return strips_; }
  Rect track_rect(int track) const;
  const Rect& tracks_area() const { return tracks_; }
  const Rect& axis_area() const { return axis_; }
  int n_tracks() const { return n_tracks_; }
  double t0() const { return t0_; }
  double t1() const { return t1_; }

 private:
  std::vector<double> starts_, ends_;  // seconds, per interval
  Rect tracks_, axis_;
  int n_tracks_ = 1;
  double t0_ = 0, t1_ = 1;
  std::vector<StripBox> strips_;
};

}  // namespace stmc::render
