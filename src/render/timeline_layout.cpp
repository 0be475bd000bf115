#include "render/timeline_layout.h"

#include <algorithm>

namespace stmc::render {

namespace {

constexpr double kAxisHeightFraction = 0.22;  // of the timeline area, for the tick labels
constexpr double kMaxAxisHeightPx = 18;
constexpr double kSidePaddingPx = 8;
constexpr double kStripGapPx = 2;  // between rows and between touching strips

}  // namespace

TimelineLayout::TimelineLayout(const Timeline& timeline, const Rect& area, double motion_s) {
  for (const auto& iv : timeline.intervals) {
    starts_.push_back(iv.start);
    ends_.push_back(iv.end);
  }
  n_tracks_ = std::max(1, timeline.n_tracks());
  if (!timeline.intervals.empty()) {
    t0_ = timeline.intervals[0].start;
    double end = timeline.intervals[0].end;
    for (const auto& iv : timeline.intervals) {
      t0_ = std::min(t0_, iv.start);
      end = std::max(end, iv.end);
    }
    t1_ = std::max(end, t0_ + motion_s);
  } else {
    t0_ = 0;
    t1_ = std::max(motion_s, 1e-3);
  }
  if (t1_ <= t0_) t1_ = t0_ + 1e-3;
  const double axis_h = std::min(kMaxAxisHeightPx, kAxisHeightFraction * area.h);
  tracks_ = {area.x + kSidePaddingPx, area.y, std::max(1.0, area.w - 2 * kSidePaddingPx),
             std::max(1.0, area.h - axis_h)};
  axis_ = {tracks_.x, tracks_.y + tracks_.h, tracks_.w, axis_h};
  for (size_t i = 0; i < timeline.intervals.size(); ++i) {
    const auto& iv = timeline.intervals[i];
    const Rect row = track_rect(iv.track);
    const double x0 = x_of_time(iv.start), x1 = x_of_time(iv.end);
    StripBox box;
    box.interval = static_cast<int>(i);
    box.track = iv.track;
    box.rect = {x0 + 0.5 * kStripGapPx, row.y + 0.5 * kStripGapPx,
                std::max(1.0, x1 - x0 - kStripGapPx), std::max(1.0, row.h - kStripGapPx)};
    strips_.push_back(box);
  }
}

double TimelineLayout::x_of_time(double t_s) const {
  const double u = std::clamp((t_s - t0_) / (t1_ - t0_), 0.0, 1.0);
  return tracks_.x + u * tracks_.w;
}

bool TimelineLayout::active(int interval, double t_s) const {
  const auto i = static_cast<size_t>(interval);
  return i < starts_.size() && starts_[i] <= t_s && t_s < ends_[i];
}

Rect TimelineLayout::track_rect(int track) const {
  const double row_h = tracks_.h / n_tracks_;
  const int t = std::clamp(track, 0, n_tracks_ - 1);
  return {tracks_.x, tracks_.y + t * row_h, tracks_.w, row_h};
}

}  // namespace stmc::render
