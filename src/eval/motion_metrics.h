// Realism metrics on joint sequences (spec §10, the intended definitions): the transition
// distance at every interior boundary, foot skating and peak jerk around the seams.
// Joints are [T, J, 3] (J >= 22, only the 22 body joints are used), Z-up, metres, `fps` Hz.
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

namespace stmc::eval {

inline constexpr int kMetricJoints = 22;

// A view of a joint array: [n_frames, n_joints, 3] doubles, row-major.
struct JointsView {
  const double* data = nullptr;
  int n_frames = 0;
  int n_joints = 0;
  const double* at(int t, int j) const {
    return data + (static_cast<size_t>(t) * n_joints + j) * 3;
  }
};

// Every interior boundary of the intervals ([start, end) frames): the sorted, unique starts and
// ends p with 0 < p < n_frames (the reference evaluator's selection drops one more: spec §10,
// golden README §6 quirk 3; this is the intended one).
std::vector<int> interior_boundaries(const std::vector<std::pair<int, int>>& intervals,
                                     int n_frames);
// The points of a single-interval motion (One Text baseline, ground-truth clips): N//4, 2N//4,
// 3N//4 (spec §10), the ones with 0 < p < N.
std::vector<int> quarter_points(int n_frames);

// Transition distance at frame p (cm): 100 · mean over the 22 joints of
// ‖(J[p,j] − J[p,0]) − (J[p−1,j] − J[p−1,0])‖₂, the pelvis-relative frame-to-frame motion
// (golden metrics.json "definition"; the pelvis row counts, as 0). Needs 1 <= p < T.
double transition_distance_at(const JointsView& joints, int p);
// Mean over the points (NaN when there are none).
double transition_distance(const JointsView& joints, const std::vector<int>& points);

// Foot skating (cm/s): the horizontal speed of the feet (SMPL 10, 11) between consecutive frames
// in which the foot is in contact, i.e. at most `contact_height` m above the motion's floor
// (the lowest joint height over all frames) in both frames. A planted foot scores 0.
struct FootSkating {
  double speed_cm_s = 0;     // mean horizontal speed over the contact pairs (NaN if none)
  double sliding_ratio = 0;  // fraction of contact pairs faster than `slide_speed` (m/s)
  int contact_pairs = 0;
};
FootSkating foot_skating(const JointsView& joints, double fps, double contact_height = 0.05,
                         double slide_speed = 0.1);

// Floor penetration (cm) against the floor z = `floor_z`: per frame the depth of the lowest of
// all `n_joints` joints below it (0 when above); the deepest over frames and the mean over frames.
struct FloorPenetration {
  double deepest_cm = 0;
  double mean_cm = 0;
};
FloorPenetration floor_penetration(const JointsView& joints, double floor_z = 0.0);

// Peak jerk around seams (m/s³): the jerk of joint j at frame t is the third difference
// (J[t] − 3J[t−1] + 3J[t−2] − J[t−3])·fps³ of its world position; per frame the mean over the
// 22 joints of its norm; per point p the maximum over frames t in [p − window, p + window + 2]
// (a jump at p shows in the differences at p, p+1, p+2), clipped to [3, T); mean over the points
// (NaN when none). A constant-velocity motion scores 0; a jump of d metres of every joint at p
// scores 2·d·fps³.
double seam_peak_jerk(const JointsView& joints, const std::vector<int>& points, double fps,
                      int window = 5);

}  // namespace stmc::eval
