// The motion side of editing (docs/editing.md): putting regenerated frames back between the
// kept frames of a base motion, so that the kept frames are the base's exactly.
//
// The smplrifke features (spec §6) carry the root path as velocities, so frames decoded after
// an edited span would be shifted by whatever the span's velocities integrate to. Instead the
// kept frames are copied from the base Motion, the edited frames are decoded from their own
// features anchored at the base's heading and pelvis where the span starts, and the span's
// velocities are first corrected (evenly over its frames) so that the path arrives where the
// base's continues: the closure, reported so callers can see how far it had to pull.
// Torch-free.
#pragma once

#include <vector>

#include "stmc/motion.h"
#include "stmc/plan.h"

namespace stmc::motion {

// The heading (rad) of a frame's global orientation: the Z angle of its ZYX Euler
// decomposition, as the smplrifke encoder splits it off (spec §6).
double motion_heading(const Motion& motion, int frame);
// The lowest joint height over all frames: what the encoder subtracts (feature 0's ground).
double motion_ground(const Motion& motion);

// How far a closure moved the end of a span: the heading and XY position the span's own
// velocities missed the target by.
struct RootClosure {
  double heading_rad = 0;
  double position_m = 0;
};

// feats [T, 205] (smplrifke, unnormalized) of a motion whose frame `start` has heading
// `heading_start` and pelvis XY `pos_start`. Adds constant corrections to the heading velocity
// (feature 3) and to the world-frame XY velocity (features 1..2, rotated into each frame's
// heading) of frames [start, end) so that frame `end` (< T) gets heading `heading_end` (modulo
// 2π) and pelvis XY `pos_end`. Returns the corrections' size before they were applied.
RootClosure close_root_span(std::vector<double>& feats, int start, int end, double heading_start,
                            const double pos_start[2], double heading_end, const double pos_end[2]);

// The root path the features integrate to from frame `start` at (heading_start, pos_start):
// heading and pelvis XY of frames start..end (end inclusive, <= T). Returns [n, 3] (θ, x, y).
std::vector<double> integrate_root_path(const std::vector<double>& feats, int start, int end,
                                        double heading_start, const double pos_start[2]);

// An edit put together: `feats` [T, 205] unnormalized, already equal to the base's features
// outside `spans` (sorted, disjoint frame spans in [0, T)); frames of the base beyond its end
// (base.n_frames < T) must be in a span. Spans that end before T are closed onto the base's
// next frame (close_root_span), then every span is decoded anchored at the base's heading and
// pelvis at its start (its first frame's, for a span at frame 0) and at the base's ground; all
// other frames are the base's, copied. `closures` gets one entry per span (zero for a span that
// runs to the end).
Motion splice_edit(const Motion& base, std::vector<double> feats, int n_frames,
                   const std::vector<FrameSpan>& spans, std::vector<RootClosure>* closures);

}  // namespace stmc::motion
