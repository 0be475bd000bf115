#include "engine/constraints.h"

#include "generation/request_text.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>

#include "motion/body_part_features.h"
#include "motion/kinematics.h"
#include "motion/motion_edit.h"
#include "motion/rest_pose.h"
#include "motion/rotation.h"
#include "motion/skeleton.h"
#include "motion/smplrifke.h"
#include "stmc/error.h"
#include "stmc/motion_files.h"

namespace stmc {

namespace {}  // namespace

namespace engine {

namespace rifke = motion::smplrifke;

std::vector<double> pose_features_of_frame(const Motion& motion, int frame) {
  const std::vector<double> f = rifke::encode(motion);
  return std::vector<double>(f.begin() + static_cast<ptrdiff_t>(frame) * rifke::kNumFeats,
                             f.begin() + static_cast<ptrdiff_t>(frame + 1) * rifke::kNumFeats);
}

std::vector<double> pose_features_of_rotations(const std::vector<double>& rotations) {
  Motion m;
  m.n_frames = 2;
  m.poses.reserve(2 * rotations.size());
  for (int t = 0; t < 2; ++t) m.poses.insert(m.poses.end(), rotations.begin(), rotations.end());
  m.trans.assign(6, 0.0);
  const std::vector<double> rest = motion::rest_joints_from_lengths(motion::default_bone_lengths());
  m.joints = motion::forward_kinematics(m.poses, m.trans, rest, 2);
  return pose_features_of_frame(m, 0);
}

double pose_feature_error(const double* a, const double* b, const std::vector<int>& joints) {
  double worst = 0;
  for (int j : joints) {
    const double* pa = a + rifke::kLocalJoints + 3 * (j - 1);
    const double* pb = b + rifke::kLocalJoints + 3 * (j - 1);
    worst = std::max(worst, std::hypot(pa[0] - pb[0], pa[1] - pb[1], pa[2] - pb[2]));
  }
  return worst;
}

ResolvedConstraints resolve_constraints(const Timeline& tl, int max_t, double fps,
                                        const GenerateOptions& o, bool edit) {
  ResolvedConstraints rc;
  rc.max_t = max_t;
  rc.loop = tl.loop;
  rc.start_heading = rifke::kExtractJointsFirstAngle;
  const double t0 = generation::timeline_start(tl);
  const auto frame_of = [&](double seconds) { return seconds_to_frame(seconds - t0, fps); };

  if (edit) {
    const Motion& base = *o.edit_base;
    rc.spans = edit_spans(o, tl, max_t, fps);  // the request's rules (src/generation/)
    rc.base = &base;
    rc.base_feats = rifke::encode(base);
    // The hold: 1 on kept frames; inside a span it falls linearly to 0 over the margin from
    // each side that borders kept frames (no ramp at the motion's ends).
    const int m = static_cast<int>(std::lround(o.edit_margin_s * fps));
    rc.hold.assign(static_cast<size_t>(max_t), 1.0f);
    for (const FrameSpan& s : rc.spans) {
      for (int t = s.start; t < s.end; ++t) {
        int d = 1 << 30;
        if (s.start > 0) d = std::min(d, t - s.start + 1);
        if (s.end < max_t) d = std::min(d, s.end - t);
        rc.hold[t] = d <= m ? static_cast<float>(1.0 - static_cast<double>(d) / (m + 1)) : 0.0f;
      }
    }
    rc.start_heading = motion::motion_heading(base, 0);
    rc.start_pos[0] = base.joints[0];
    rc.start_pos[1] = base.joints[1];
  }
  check_constraints(tl, max_t, fps, o, rc.spans);  // the request's rules (src/generation/)

  for (const PoseKeyframe& k : tl.keyframes) {
    const std::string at = (k.location.empty() ? std::string("keyframe") : k.location) + ": ";
    ResolvedKeyframe r;
    r.location = k.location;
    r.frame = frame_of(k.time);
    if (!k.motion.empty()) {
      const Motion src = load_motion_file(k.motion);
      if (src.n_frames < 2 || k.frame < 0 || k.frame >= src.n_frames)
        throw_invalid(at + "frame " + std::to_string(k.frame) + " is not a frame of " + k.motion +
                      " (" + std::to_string(src.n_frames) + " frames; it needs at least 2)");
      r.values = pose_features_of_frame(src, k.frame);
      r.bones = motion::median_bone_lengths(src.joints, src.n_frames);
    } else if (k.rotations.size() == static_cast<size_t>(kNumBodyJoints) * 3) {
      r.values = pose_features_of_rotations(k.rotations);
      r.bones = motion::default_bone_lengths();
    } else {
      throw_internal(at + "no pose (check_constraints lets none through)");
    }
    const BodyPartSet parts = k.bodyparts == 0 ? kAllBodyParts : k.bodyparts;
    for (int f : motion::body_part_set_feature_indices(parts))
      if (f > rifke::kVelHeading) r.features.push_back(f);  // pose features: not the root's
    for (int j = 1; j < kNumJoints; ++j)
      if (parts & body_part_bit(motion::joint_body_parts()[j])) r.joints.push_back(j);
    rc.keyframes.push_back(std::move(r));
  }

  for (const RootWaypoint& w : tl.waypoints) {
    ResolvedWaypoint r;
    r.location = w.location;
    r.frame = frame_of(w.time);
    r.x = w.x, r.y = w.y, r.heading = w.heading;
    rc.waypoints.push_back(r);
  }
  // An edit's windows end where the base goes on: their ends are waypoints too (the base's
  // pelvis and heading), so the model walks the window to where the base continues and the
  // closure (motion::splice_edit) is left with little to do. The STMC sampler only (x0 guidance).
  const bool sinc = o.mode == GenerationMode::kSinc || o.mode == GenerationMode::kSincLerp;
  if (edit && !sinc) {
    std::vector<ResolvedWaypoint> all = rc.waypoints;
    for (const FrameSpan& s : rc.spans) {
      for (const int f : {s.start, s.end}) {
        if (f <= 0 || f >= rc.max_t || f >= rc.base->n_frames) continue;
        if (std::any_of(all.begin(), all.end(), [f](const auto& w) { return w.frame == f; }))
          continue;
        ResolvedWaypoint a;
        a.frame = f;
        a.x = rc.base->joints[static_cast<size_t>(f) * kNumJoints * 3];
        a.y = rc.base->joints[static_cast<size_t>(f) * kNumJoints * 3 + 1];
        a.heading = motion::motion_heading(*rc.base, f);
        a.anchor = true;
        all.push_back(a);
      }
    }
    std::stable_sort(all.begin(), all.end(),
                     [](const auto& a, const auto& b) { return a.frame < b.frame; });
    rc.waypoints = std::move(all);
  }
  if (o.waypoint_steps < 0 || o.waypoint_steps > 100)
    throw_invalid("waypoint_steps must be in 0..100");
  if (tl.loop && !(o.loop_seconds > 0.0 && o.loop_seconds <= 10.0))
    throw_invalid("loop_seconds must be in (0, 10]");
  return rc;
}

namespace {

// The decoder's root path (spec §6) of the velocities v [T, 3] (vx, vy in the heading frame,
// dθ) from the timeline's start: θ_t = θ_0 + Σ_{s<t} dθ_s, p_t = p_0 + Σ_{s<t} Rz(θ_s) v_s.
// `hold_heading`: the positions take θ detached (no gradient through it).
std::array<torch::Tensor, 3> root_path(const torch::Tensor& v, const ResolvedConstraints& rc,
                                       bool hold_heading) {
  const int64_t T = v.size(0);
  const torch::Tensor vx = v.select(1, 0), vy = v.select(1, 1), dth = v.select(1, 2);
  const torch::Tensor zero = torch::zeros({1}, v.options());
  const torch::Tensor th =
      rc.start_heading + torch::cat({zero, torch::cumsum(dth, 0).narrow(0, 0, T - 1)});
  const torch::Tensor h = hold_heading ? th.detach() : th;
  const torch::Tensor c = torch::cos(h), s = torch::sin(h);
  const torch::Tensor px =
      rc.start_pos[0] + torch::cat({zero, torch::cumsum(c * vx - s * vy, 0).narrow(0, 0, T - 1)});
  const torch::Tensor py =
      rc.start_pos[1] + torch::cat({zero, torch::cumsum(s * vx + c * vy, 0).narrow(0, 0, T - 1)});
  return {th, px, py};
}

}  // namespace

torch::Tensor guide_waypoints(const torch::Tensor& x0,
                              const std::vector<ResolvedConstraints>& constraints,
                              const torch::Tensor& mean, const torch::Tensor& scale, int steps) {
  torch::Tensor out = x0;
  bool cloned = false;
  const torch::Tensor m = mean.narrow(0, rifke::kVelXY, 3);    // [3]
  const torch::Tensor sc = scale.narrow(0, rifke::kVelXY, 3);  // [3]
  for (size_t i = 0; i < constraints.size(); ++i) {
    const ResolvedConstraints& rc = constraints[i];
    if (rc.waypoints.empty()) continue;
    const int64_t T = rc.max_t;
    torch::Tensor v =
        (x0[static_cast<int64_t>(i)].narrow(0, 0, T).narrow(1, rifke::kVelXY, 3) * sc + m)
            .detach()
            .to(torch::kFloat64);  // [T, 3]: vx, vy (heading frame), dθ
    torch::AutoGradMode grad_mode(true);
    for (int k = 0; k < steps; ++k) {
      v.requires_grad_(true);
      // The position loss moves the XY velocities only: through the heading its gradient has
      // the lever arm of the whole path behind it, and steps on it would swing the path about.
      const auto [th, px, py] = root_path(v, rc, true);
      torch::Tensor loss = torch::zeros({}, v.options());
      for (const ResolvedWaypoint& w : rc.waypoints) {
        const double inv = 1.0 / (2.0 * w.frame);
        loss = loss + inv * ((px[w.frame] - w.x).square() + (py[w.frame] - w.y).square());
        if (w.heading) {
          const torch::Tensor d = th[w.frame] - *w.heading;
          loss = loss + inv * torch::atan2(torch::sin(d), torch::cos(d)).square();
        }
      }
      const torch::Tensor g = torch::autograd::grad({loss}, {v})[0];
      v = (v - 0.5 * g).detach();
    }
    if (!cloned) out = x0.clone(), cloned = true;
    out[static_cast<int64_t>(i)]
        .narrow(0, 0, T)
        .narrow(1, rifke::kVelXY, 3)
        .copy_(((v.to(torch::kFloat32) - m) / sc));
  }
  return out;
}

torch::Tensor waypoint_loss(const torch::Tensor& x0,
                            const std::vector<ResolvedConstraints>& constraints,
                            const torch::Tensor& mean, const torch::Tensor& scale) {
  const torch::Tensor m = mean.narrow(0, rifke::kVelXY, 3);    // [3]
  const torch::Tensor sc = scale.narrow(0, rifke::kVelXY, 3);  // [3]
  torch::Tensor loss = torch::zeros({}, x0.options());
  for (size_t i = 0; i < constraints.size(); ++i) {
    const ResolvedConstraints& rc = constraints[i];
    if (rc.waypoints.empty()) continue;
    const int64_t T = rc.max_t;
    const torch::Tensor v =
        x0[static_cast<int64_t>(i)].narrow(0, 0, T).narrow(1, rifke::kVelXY, 3) * sc + m;
    const auto [th, px, py] = root_path(v, rc, false);
    for (const ResolvedWaypoint& w : rc.waypoints) {
      loss = loss + (px[w.frame] - w.x).square() + (py[w.frame] - w.y).square();
      if (w.heading) {
        const torch::Tensor d = th[w.frame] - *w.heading;
        loss = loss + torch::atan2(torch::sin(d), torch::cos(d)).square();
      }
    }
  }
  return loss;
}

torch::Tensor project_waypoints(const torch::Tensor& x0,
                                const std::vector<ResolvedConstraints>& constraints,
                                const torch::Tensor& mean, const torch::Tensor& scale,
                                double strength) {
  torch::Tensor out = x0;
  bool cloned = false;
  const size_t F = rifke::kNumFeats;
  for (size_t i = 0; i < constraints.size(); ++i) {
    const ResolvedConstraints& rc = constraints[i];
    if (rc.waypoints.empty()) continue;
    const int64_t T = rc.max_t;
    const torch::Tensor m = mean.narrow(0, rifke::kVelXY, 3);
    const torch::Tensor sc = scale.narrow(0, rifke::kVelXY, 3);
    const torch::Tensor v0 =
        (x0[static_cast<int64_t>(i)].narrow(0, 0, T).narrow(1, rifke::kVelXY, 3) * sc + m)
            .to(torch::kFloat64)
            .contiguous();  // [T, 3]
    std::vector<double> f(static_cast<size_t>(T) * F, 0.0);
    const double* pv = v0.data_ptr<double>();
    for (int64_t t = 0; t < T; ++t)
      for (int c = 0; c < 3; ++c) f[t * F + rifke::kVelXY + c] = pv[t * 3 + c];
    // Segment by segment, from the start (or the last waypoint) to the next waypoint.
    int start = 0;
    double th = rc.start_heading, pos[2] = {rc.start_pos[0], rc.start_pos[1]};
    for (const ResolvedWaypoint& w : rc.waypoints) {
      const std::vector<double> path = motion::integrate_root_path(f, start, w.frame, th, pos);
      const double* end = &path[path.size() - 3];
      const double target_th =
          w.heading ? end[0] + strength * std::remainder(*w.heading - end[0], 2 * 3.14159265358979)
                    : end[0];
      const double target[2] = {end[1] + strength * (w.x - end[1]),
                                end[2] + strength * (w.y - end[2])};
      motion::close_root_span(f, start, w.frame, th, pos, target_th, target);
      th = target_th, pos[0] = target[0], pos[1] = target[1], start = w.frame;
    }
    torch::Tensor v = torch::empty({T, 3}, torch::kFloat64);
    double* pw = v.data_ptr<double>();
    for (int64_t t = 0; t < T; ++t)
      for (int c = 0; c < 3; ++c) pw[t * 3 + c] = f[t * F + rifke::kVelXY + c];
    if (!cloned) out = x0.clone(), cloned = true;
    out[static_cast<int64_t>(i)]
        .narrow(0, 0, T)
        .narrow(1, rifke::kVelXY, 3)
        .copy_((v.to(torch::kFloat32) - m) / sc);
  }
  return out;
}

Motion finish_constrained(const float* feats, const ResolvedConstraints& rc, double fps,
                          ConstraintReport* report) {
  const size_t F = rifke::kNumFeats;
  std::vector<double> f(feats, feats + static_cast<size_t>(rc.max_t) * F);
  for (const ResolvedKeyframe& k : rc.keyframes)
    for (int idx : k.features) f[k.frame * F + idx] = k.values[idx];
  if (rc.base == nullptr)
    return rifke::decode_motion(f.data(), rc.max_t, rifke::kExtractJointsFirstAngle, fps);
  // Kept frames: the base's features exactly (the margin's blend is the sampler's).
  std::vector<char> edited(static_cast<size_t>(rc.max_t), 0);
  for (const FrameSpan& s : rc.spans)
    for (int t = s.start; t < s.end; ++t) edited[t] = 1;
  for (int t = 0; t < rc.base->n_frames; ++t)
    if (!edited[t]) std::copy_n(&rc.base_feats[t * F], F, &f[t * F]);
  std::vector<motion::RootClosure> closures;
  Motion m = motion::splice_edit(*rc.base, std::move(f), rc.max_t, rc.spans, &closures);
  report->regenerated = rc.spans;
  for (const auto& c : closures) {
    report->closure_m.push_back(c.position_m);
    report->closure_heading_rad.push_back(c.heading_rad);
  }
  return m;
}

void restore_kept_frames(Motion& motion, const Motion& from, const std::vector<FrameSpan>& spans) {
  std::vector<char> edited(static_cast<size_t>(motion.n_frames), 0);
  for (const FrameSpan& s : spans)
    for (int t = s.start; t < s.end; ++t) edited[t] = 1;
  for (int t = 0; t < motion.n_frames; ++t) {
    if (edited[t]) continue;
    const size_t p = static_cast<size_t>(t) * kNumBodyJoints * 3;
    const size_t j = static_cast<size_t>(t) * kNumJoints * 3;
    std::copy_n(&from.poses[p], kNumBodyJoints * 3, &motion.poses[p]);
    std::copy_n(&from.trans[t * 3ull], 3, &motion.trans[t * 3ull]);
    std::copy_n(&from.joints[j], kNumJoints * 3, &motion.joints[j]);
  }
}

void restore_keyframe_poses(Motion& cleaned, const ResolvedConstraints& rc, int radius) {
  if (rc.keyframes.empty()) return;
  const int T = cleaned.n_frames;
  constexpr int J = kNumBodyJoints;
  const auto local = [&](int t, int j) {
    const double* p = &cleaned.poses[(static_cast<size_t>(t) * J + j) * 3];
    return motion::axis_angle_to_matrix({p[0], p[1], p[2]});
  };
  bool any = false;
  for (const ResolvedKeyframe& k : rc.keyframes) {
    const int tk = k.frame;
    if (tk < 0 || tk >= T) continue;
    // The constrained joints with a rotation (hands 22, 23 have none: their wrists do) and
    // their ancestors.
    std::array<bool, J> changed{};
    for (int j : k.joints)
      for (int a = j < J ? j : motion::kSmplParents[j]; a > 0; a = motion::kSmplParents[a])
        changed[a] = true;
    // The pose's rotations: its pelvis without its heading (as the decoder reads feature 4..9).
    std::array<motion::Mat3, J> src, src_global, model, model_global, target_global;
    for (int j = 0; j < J; ++j) {
      src[j] = motion::rotation_6d_to_matrix(&k.values[rifke::kRot6d + 6 * j]);
      model[j] = local(tk, j);
    }
    const motion::Vec3 sz = motion::matrix_to_euler_zyx(src[0]);
    src[0] = motion::rot_y(sz[1]) * motion::rot_x(sz[2]);
    const motion::Vec3 mz = motion::matrix_to_euler_zyx(model[0]);
    const motion::Mat3 heading = motion::rot_z(mz[0]);
    for (int j = 0; j < J; ++j) {
      const int p = motion::kSmplParents[j];
      src_global[j] = j == 0 ? src[0] : src_global[p] * src[j];
      model_global[j] = j == 0 ? model[0] : model_global[p] * model[j];
    }
    // New orientations at the keyframe, in the motion's own heading: the pelvis's tilt, the
    // constrained joints and their ancestors take the pose's (so the constrained joints land
    // where the pose has them, root-relative, whatever the skeleton); the pelvis's other
    // children (the legs of an arm keyframe) keep their orientation in the world, so the feet
    // stay nearly where they were; every other free joint keeps its local rotation.
    target_global[0] = heading * src[0];
    for (int j = 1; j < J; ++j) {
      const int p = motion::kSmplParents[j];
      if (changed[j])
        target_global[j] = heading * src_global[j];
      else if (p == 0)
        target_global[j] = model_global[j];
      else
        target_global[j] = target_global[p] * model[j];
    }
    // Each joint's change of local rotation at the keyframe, faded in over `radius` frames on
    // each side: R'(t) = slerp(I, Δ, w)·R(t).
    std::array<motion::Quat, J> delta;
    for (int j = 0; j < J; ++j) {
      const int p = motion::kSmplParents[j];
      const motion::Mat3 want =
          j == 0 ? target_global[0] : motion::transpose(target_global[p]) * target_global[j];
      delta[j] = motion::matrix_to_quat(want * motion::transpose(model[j]));
    }
    const motion::Quat identity = {1, 0, 0, 0};
    for (int d = -radius; d <= radius; ++d) {
      const int t = tk + d;
      if (t < 0 || t >= T) continue;
      const double w = 1.0 - static_cast<double>(std::abs(d)) / (radius + 1);
      for (int j = 0; j < J; ++j) {
        const motion::Mat3 r =
            motion::quat_to_matrix(motion::quat_slerp(identity, delta[j], w)) * local(t, j);
        const motion::Vec3 aa = motion::matrix_to_axis_angle(r);
        double* p = &cleaned.poses[(static_cast<size_t>(t) * J + j) * 3];
        p[0] = aa[0], p[1] = aa[1], p[2] = aa[2];
      }
    }
    any = true;
  }
  if (!any) return;
  const std::vector<double> rest =
      motion::rest_joints_from_lengths(motion::median_bone_lengths(cleaned.joints, T));
  cleaned.joints = motion::forward_kinematics(cleaned.poses, cleaned.trans, rest, T);
}

void measure_constraints(const Motion& motion, const ResolvedConstraints& rc,
                         ConstraintReport* report) {
  report->keyframe_error_m.clear();
  report->waypoint_error_m.clear();
  if (!rc.keyframes.empty() && motion.n_frames >= rifke::kMinEncodeFrames) {
    const std::vector<double> f = rifke::encode(motion);
    for (const ResolvedKeyframe& k : rc.keyframes)
      report->keyframe_error_m.push_back(pose_feature_error(
          &f[static_cast<size_t>(k.frame) * rifke::kNumFeats], k.values.data(), k.joints));
  }
  for (const ResolvedWaypoint& w : rc.waypoints)
    if (!w.anchor)
      report->waypoint_error_m.push_back(
          std::hypot(motion.trans[w.frame * 3ull] - w.x, motion.trans[w.frame * 3ull + 1] - w.y));
}

}  // namespace engine
}  // namespace stmc
