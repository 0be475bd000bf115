#include "motion/motion_edit.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "motion/rotation.h"
#include "motion/smplrifke.h"
#include "stmc/error.h"

namespace stmc::motion {
namespace {

namespace rifke = smplrifke;
constexpr double kPi = 3.14159265358979323846;

double wrap_angle(double a) {
  a = std::fmod(a + kPi, 2 * kPi);
  if (a < 0) a += 2 * kPi;
  return a - kPi;
}

double* frame_feats(std::vector<double>& feats, int t) {
  return feats.data() + static_cast<size_t>(t) * rifke::kNumFeats;
}

// The pelvis XY the encoder reads (joints[:, 0, :2]).
void pelvis_xy(const Motion& m, int frame, double out[2]) {
  const double* j = &m.joints[static_cast<size_t>(frame) * kNumJoints * 3];
  out[0] = j[0];
  out[1] = j[1];
}

}  // namespace

double motion_heading(const Motion& motion, int frame) {
  const double* aa = &motion.poses[static_cast<size_t>(frame) * kNumBodyJoints * 3];
  return matrix_to_euler_zyx(axis_angle_to_matrix({aa[0], aa[1], aa[2]}))[0];
}

double motion_ground(const Motion& motion) {
  double g = 0;
  for (size_t i = 2; i < motion.joints.size(); i += 3)
    g = i == 2 ? motion.joints[i] : std::min(g, motion.joints[i]);
  return g;
}

std::vector<double> integrate_root_path(const std::vector<double>& feats, int start, int end,
                                        double heading_start, const double pos_start[2]) {
  std::vector<double> out;
  out.reserve(static_cast<size_t>(end - start + 1) * 3);
  double th = heading_start, x = pos_start[0], y = pos_start[1];
  for (int t = start; t <= end; ++t) {
    out.insert(out.end(), {th, x, y});
    if (t == end) break;
    const double* f = feats.data() + static_cast<size_t>(t) * rifke::kNumFeats;
    const double c = std::cos(th), s = std::sin(th);
    x += c * f[rifke::kVelXY] - s * f[rifke::kVelXY + 1];
    y += s * f[rifke::kVelXY] + c * f[rifke::kVelXY + 1];
    th += f[rifke::kVelHeading];
  }
  return out;
}

RootClosure close_root_span(std::vector<double>& feats, int start, int end, double heading_start,
                            const double pos_start[2], double heading_end,
                            const double pos_end[2]) {
  const int n = end - start;
  if (n < 1 || static_cast<size_t>(end) * rifke::kNumFeats >= feats.size() + rifke::kNumFeats)
    throw_internal("close_root_span: bad span");
  RootClosure r;
  // Heading first: it turns the velocities the position then sums.
  double th_sum = 0;
  for (int t = start; t < end; ++t) th_sum += frame_feats(feats, t)[rifke::kVelHeading];
  const double dth = wrap_angle(heading_end - (heading_start + th_sum));
  r.heading_rad = std::abs(dth);
  for (int t = start; t < end; ++t) frame_feats(feats, t)[rifke::kVelHeading] += dth / n;
  const std::vector<double> path = integrate_root_path(feats, start, end, heading_start, pos_start);
  const double* last = &path[static_cast<size_t>(n) * 3];
  const double dx = (pos_end[0] - last[1]) / n, dy = (pos_end[1] - last[2]) / n;
  r.position_m = std::hypot(pos_end[0] - last[1], pos_end[1] - last[2]);
  for (int t = start; t < end; ++t) {
    const double th = path[static_cast<size_t>(t - start) * 3];
    const double c = std::cos(th), s = std::sin(th);
    double* f = frame_feats(feats, t);
    f[rifke::kVelXY] += c * dx + s * dy;  // Rz(θ)ᵀ (dx, dy)
    f[rifke::kVelXY + 1] += -s * dx + c * dy;
  }
  return r;
}

Motion splice_edit(const Motion& base, std::vector<double> feats, int n_frames,
                   const std::vector<FrameSpan>& spans, std::vector<RootClosure>* closures) {
  base.validate();
  if (feats.size() != static_cast<size_t>(n_frames) * rifke::kNumFeats)
    throw_internal("splice_edit: features must be [T, 205]");
  std::vector<char> edited(static_cast<size_t>(n_frames), 0);
  for (size_t i = 0; i < spans.size(); ++i) {
    const FrameSpan& s = spans[i];
    if (s.start < 0 || s.end > n_frames || s.start >= s.end ||
        (i > 0 && s.start < spans[i - 1].end))
      throw_internal("splice_edit: spans must be sorted, disjoint and inside [0, T)");
    for (int t = s.start; t < s.end; ++t) edited[t] = 1;
  }
  for (int t = base.n_frames; t < n_frames; ++t)
    if (!edited[t]) throw_internal("splice_edit: base frames missing outside the spans");

  Motion out;
  out.fps = base.fps;
  out.n_frames = n_frames;
  out.poses.assign(static_cast<size_t>(n_frames) * kNumBodyJoints * 3, 0.0);
  out.trans.assign(static_cast<size_t>(n_frames) * 3, 0.0);
  out.joints.assign(static_cast<size_t>(n_frames) * kNumJoints * 3, 0.0);
  const auto copy_frame = [&](const Motion& from, int src, int dst) {
    std::copy_n(&from.poses[static_cast<size_t>(src) * kNumBodyJoints * 3], kNumBodyJoints * 3,
                &out.poses[static_cast<size_t>(dst) * kNumBodyJoints * 3]);
    std::copy_n(&from.trans[static_cast<size_t>(src) * 3], 3, &out.trans[dst * 3ull]);
    std::copy_n(&from.joints[static_cast<size_t>(src) * kNumJoints * 3], kNumJoints * 3,
                &out.joints[static_cast<size_t>(dst) * kNumJoints * 3]);
  };
  for (int t = 0; t < n_frames; ++t)
    if (!edited[t]) copy_frame(base, t, t);

  const double ground = motion_ground(base);
  if (closures != nullptr) closures->clear();
  for (const FrameSpan& s : spans) {
    // The anchor: the base's root at the span's first frame. Its heading and position follow
    // from the kept frames before it (features of frames < start), so they are the base's.
    double th0, p0[2];
    if (s.start < base.n_frames) {
      th0 = motion_heading(base, s.start);
      pelvis_xy(base, s.start, p0);
    } else {  // a continuation: one step on from the base's last frame
      const int a = base.n_frames - 1;
      pelvis_xy(base, a, p0);
      const std::vector<double> step =
          integrate_root_path(feats, a, a + 1, motion_heading(base, a), p0);
      th0 = step[3], p0[0] = step[4], p0[1] = step[5];
    }
    RootClosure c;
    if (s.end < n_frames) {
      double p1[2];
      pelvis_xy(base, s.end, p1);
      c = close_root_span(feats, s.start, s.end, th0, p0, motion_heading(base, s.end), p1);
    }
    if (closures != nullptr) closures->push_back(c);
    const Motion part = rifke::decode_motion(
        feats.data() + static_cast<size_t>(s.start) * rifke::kNumFeats, s.length(), th0, base.fps);
    for (int t = 0; t < s.length(); ++t) {
      copy_frame(part, t, s.start + t);
      double* tr = &out.trans[static_cast<size_t>(s.start + t) * 3];
      tr[0] += p0[0], tr[1] += p0[1], tr[2] += ground;
      double* jt = &out.joints[static_cast<size_t>(s.start + t) * kNumJoints * 3];
      for (int j = 0; j < kNumJoints; ++j)
        jt[3 * j] += p0[0], jt[3 * j + 1] += p0[1], jt[3 * j + 2] += ground;
    }
  }
  out.validate();
  return out;
}

}  // namespace stmc::motion
