// Editing and constraints resolved for one timeline (docs/editing.md): the base motion's
// features and regenerated frame spans, pose keyframes as feature values, root waypoints in
// frames. Everything is checked here, before any denoising, with messages naming the field.
#pragma once

#include <torch/torch.h>

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "stmc/engine.h"
#include "stmc/motion.h"
#include "stmc/plan.h"
#include "stmc/timeline.h"

namespace stmc::engine {

struct ResolvedKeyframe {
  int frame = 0;
  std::vector<int> features;   // the constrained features (pose features of the body parts)
  std::vector<double> values;  // [205] unnormalized smplrifke features of the pose
  std::vector<int> joints;     // the constrained joints (1..23), for the error
  std::array<double, kNumJoints> bones{};  // the pose's skeleton (bone lengths, m)
  std::string location;
};

struct ResolvedWaypoint {
  int frame = 0;
  double x = 0, y = 0;
  std::optional<double> heading;
  std::string location;
  bool anchor = false;  // an edit window's end: the base's root there (not reported)
};

struct ResolvedConstraints {
  int max_t = 0;
  // Editing: the base, its features [n_base, 205], the regenerated spans (sorted, merged) and
  // the base's hold per frame [max_t] (1 outside the spans, ramping to 0 inside the margin).
  const Motion* base = nullptr;
  std::vector<double> base_feats;
  std::vector<FrameSpan> spans;
  std::vector<float> hold;
  std::vector<ResolvedKeyframe> keyframes;
  std::vector<ResolvedWaypoint> waypoints;
  // Where the root path starts (frame 0): the base's, else the decoder's (π, origin).
  double start_heading = 0;
  double start_pos[2] = {0, 0};
  bool loop = false;
  bool any() const { return base != nullptr || !keyframes.empty() || !waypoints.empty() || loop; }
  // A waypoint the user gave (not an edit window's end anchor).
  bool any_user_waypoint() const {
    for (const ResolvedWaypoint& w : waypoints)
      if (!w.anchor) return true;
    return false;
  }
};

// `timeline` as given (before onetext/singletrack), `max_t` the plan's frames.
ResolvedConstraints resolve_constraints(const Timeline& timeline, int max_t, double fps,
                                        const GenerateOptions& options, bool edit);

// The pose features [205] of one pose: frame `frame` of `motion` (>= 2 frames), or axis-angle
// rotations [22 x 3] on the default skeleton.
std::vector<double> pose_features_of_frame(const Motion& motion, int frame);
std::vector<double> pose_features_of_rotations(const std::vector<double>& rotations);

// The largest distance (m) of `joints` (1..23) between two feature rows, root-relative in the
// heading frame (the local-joint features).
double pose_feature_error(const double* a, const double* b, const std::vector<int>& joints);

// Root waypoint guidance on the combined x0 [S, T, F] (normalized): `steps` gradient steps per
// call on Σ_w |p(f_w) − target_w|² / (2 f_w) (+ the heading's, when given) through the
// differentiable root decoder (heading and XY path integrated from the velocity features,
// libtorch autograd). The position term moves the XY velocities (the heading is held for it),
// the heading term the heading velocities. The 1/f_w weight makes one step of size 1 close a
// single waypoint's miss. `mean`/`scale` [F]: x = x_norm·scale + mean.
torch::Tensor guide_waypoints(const torch::Tensor& x0,
                              const std::vector<ResolvedConstraints>& constraints,
                              const torch::Tensor& mean, const torch::Tensor& scale, int steps);

// The waypoint loss of the combined x0 [S, T, F] (normalized), differentiable in it, for
// reconstruction guidance: Σ over waypoints of |p(f_w) − target_w|² (m²) plus, with a heading,
// the wrapped heading error² (rad²), the root path decoded from the velocity features (heading
// and XY integrated, spec §6). A zero scalar when no timeline has waypoints.
torch::Tensor waypoint_loss(const torch::Tensor& x0,
                            const std::vector<ResolvedConstraints>& constraints,
                            const torch::Tensor& mean, const torch::Tensor& scale);

// The measured-better equivalent (docs/editing.md): the least-norm change of the XY (and, for
// waypoints with a heading, the heading) velocities that puts the decoded root on every
// waypoint, solved in closed form segment by segment (constant per frame between waypoints,
// motion::close_root_span), moved `strength` (0..1] of the way there.
torch::Tensor project_waypoints(const torch::Tensor& x0,
                                const std::vector<ResolvedConstraints>& constraints,
                                const torch::Tensor& mean, const torch::Tensor& scale,
                                double strength);

// The sampled features [max_t, 205] (unnormalized) of a constrained timeline -> its Motion:
// keyframe features set exactly, an edit's kept frames the base's (motion::splice_edit).
Motion finish_constrained(const float* feats, const ResolvedConstraints& rc, double fps,
                          ConstraintReport* report);
// Frames outside `spans` copied from `from` (the clean-up ran on the whole motion).
void restore_kept_frames(Motion& motion, const Motion& from, const std::vector<FrameSpan>& spans);
// After the clean-up (which refits one skeleton, smooths rotations and holds the feet, and so
// moves a keyframe's pose by centimetres): at each keyframe the pelvis's tilt, the constrained
// joints and their ancestors take the pose's orientations again in the motion's own heading, so
// the constrained joints are where the pose has them, root-relative (a part keyframe turns the
// torso to the pose's; the pelvis's free children keep their world orientation, so free legs
// stay nearly planted); the change fades in over `radius` frames on each side (slerp); joints
// by FK on the cleaned motion's skeleton.
void restore_keyframe_poses(Motion& cleaned, const ResolvedConstraints& rc, int radius);
// The keyframe and waypoint errors of the final motion.
void measure_constraints(const Motion& motion, const ResolvedConstraints& rc,
                         ConstraintReport* report);

}  // namespace stmc::engine
