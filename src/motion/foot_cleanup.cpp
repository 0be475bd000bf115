// clean_motion (stmc/cleanup.h): one skeleton, then foot contacts held by two-bone leg IK.
// The method, step by step, is in docs/cleanup.md.
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "motion/pose_fit.h"
#include "motion/rest_pose.h"
#include "motion/rotation.h"
#include "motion/skeleton.h"
#include "stmc/cleanup.h"
#include "stmc/error.h"

namespace stmc {

// Vec3/Mat3 arithmetic (operators, dot, cross) of motion/rotation.h.
using namespace motion;

SkeletonSource parse_skeleton_source(const std::string& name) {
  if (name == "fit") return SkeletonSource::kFitJoints;
  if (name == "rotations") return SkeletonSource::kRotations;
  throw_invalid("unknown skeleton source '" + name + "' (expected fit or rotations)");
}

std::string skeleton_source_name(SkeletonSource source) {
  return source == SkeletonSource::kFitJoints ? "fit" : "rotations";
}

namespace {

using motion::FrameRotations;
using motion::Mat3;
using motion::Vec3;

constexpr int kHip[2] = {1, 2};
constexpr int kKnee[2] = {4, 5};
constexpr int kAnkle[2] = {7, 8};
constexpr int kToe[2] = {10, 11};

// The motion on one skeleton: fixed parent-relative offsets, global rotations, pelvis path.
struct Body {
  std::array<Vec3, kNumJoints> offsets{};
  std::vector<FrameRotations> globals;
  std::vector<double> trans;
};

Vec3 joint_at(const std::vector<double>& joints, int t, int j) {
  const double* p = &joints[(static_cast<size_t>(t) * kNumJoints + j) * 3];
  return {p[0], p[1], p[2]};
}

// `smoothing` w: each joint's local rotation (kRotations) becomes the normalised quaternion
// w q[t-1] + (1 - 2w) q[t] + w q[t+1] (hemispheres aligned; ends repeat), w = 0.25 the binomial
// [1 2 1] / 4 filter: it removes the decoded rotations' frame-to-frame jitter and keeps a
// rotation at constant angular speed (to first order).
Body one_skeleton(const Motion& m, SkeletonSource source, double smoothing,
                  const std::optional<std::array<double, kNumJoints>>& bone_lengths, bool wrap) {
  Body b;
  b.trans = m.trans;
  if (source == SkeletonSource::kFitJoints) {
    motion::FittedSkeleton fit = motion::fit_skeleton(m);
    b.offsets = fit.offsets;
    b.globals = std::move(fit.globals);
    return b;
  }
  b.offsets = motion::rest_offsets(
      bone_lengths ? *bone_lengths : motion::median_bone_lengths(m.joints, m.n_frames));
  b.globals.resize(static_cast<size_t>(m.n_frames));
  const double smooth = smoothing;
  auto local_q = [&](int t, int j) {
    t = wrap ? (t + m.n_frames) % m.n_frames : std::clamp(t, 0, m.n_frames - 1);
    const double* p = &m.poses[(static_cast<size_t>(t) * kNumBodyJoints + j) * 3];
    return motion::axis_angle_to_quat({p[0], p[1], p[2]});
  };
  for (int t = 0; t < m.n_frames; ++t) {
    FrameRotations& g = b.globals[t];
    for (int j = 0; j < kNumBodyJoints; ++j) {
      motion::Quat q = local_q(t, j);
      if (smooth > 0) {
        motion::Quat a = local_q(t - 1, j), c = local_q(t + 1, j);
        auto align = [&](motion::Quat& x) {
          if (x[0] * q[0] + x[1] * q[1] + x[2] * q[2] + x[3] * q[3] < 0)
            for (double& v : x) v = -v;
        };
        align(a);
        align(c);
        for (int k = 0; k < 4; ++k) q[k] = (1 - 2 * smooth) * q[k] + smooth * (a[k] + c[k]);
      }
      const Mat3 local = motion::quat_to_matrix(q);
      g[j] = j == 0 ? local : g[motion::kSmplParents[j]] * local;
    }
  }
  return b;
}

// Writes joints (FK), poses (local rotations) and trans of `b` into `m`.
void write_back(const Body& b, Motion& m) {
  m.trans = b.trans;
  m.joints = motion::skeleton_positions(b.globals, b.trans, b.offsets);
  for (int t = 0; t < m.n_frames; ++t) {
    const FrameRotations& g = b.globals[t];
    for (int j = 0; j < kNumBodyJoints; ++j) {
      const Mat3 local = j == 0 ? g[0] : motion::transpose(g[motion::kSmplParents[j]]) * g[j];
      const Vec3 aa = motion::matrix_to_axis_angle(local);
      double* p = &m.poses[(static_cast<size_t>(t) * kNumBodyJoints + j) * 3];
      p[0] = aa[0], p[1] = aa[1], p[2] = aa[2];
    }
  }
}

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

// A smooth envelope at least `need` everywhere: a running maximum over +-r frames, then two
// running means over +-r/2 (each output frame only averages maxima of windows that contain it).
// Zero stays zero farther than 2r frames from any positive need.
std::vector<double> envelope(const std::vector<double>& need, int r) {
  const int n = static_cast<int>(need.size());
  std::vector<double> mx(n, 0.0);
  for (int t = 0; t < n; ++t)
    for (int k = std::max(0, t - r); k <= std::min(n - 1, t + r); ++k)
      mx[t] = std::max(mx[t], need[k]);
  const int h = std::max(1, r / 2);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<double> out(n, 0.0);
    for (int t = 0; t < n; ++t) {
      double s = 0;
      int c = 0;
      for (int k = t - h; k <= t + h; ++k) {
        s += mx[std::clamp(k, 0, n - 1)];
        ++c;
      }
      out[t] = s / c;
    }
    mx.swap(out);
  }
  return mx;
}

// The p-quantile (0..1) of v (a copy).
double quantile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

// Horizontal speed (m/s) of a path at frame t: central difference, one-sided at the ends.
double horizontal_speed(const std::vector<Vec3>& p, int t, double fps) {
  const int n = static_cast<int>(p.size());
  const int a = std::max(0, t - 1), b = std::min(n - 1, t + 1);
  return std::hypot(p[b][0] - p[a][0], p[b][1] - p[a][1]) * fps / std::max(1, b - a);
}

struct Run {
  int begin = 0, end = 0;  // [begin, end) frames
  Vec3 anchor{};
};

// Contacts of one point (heel or toe) over its path `p`, planted height `ref`:
//   1. seeds: runs of frames low and slow (the hysteresis thresholds of CleanupOptions), at
//      least min_contact_frames long;
//   2. each seed grown backwards to the touch-down and forwards to the lift-off: while the point
//      stays below contact_height, whatever its speed (a decoded foot often skids in at floor
//      level; the skid is part of the contact);
//   3. overlapping runs merged when their seeds lie within kMaxContactTravel of each other, else
//      cut halfway between the seeds (a foot that really moves on the floor gets two anchors);
//   4. the anchor: the mean position over the seeds' frames (where the point is slow: a skid is
//      held where the foot comes to rest), at least on the floor.
constexpr double kMaxContactTravel = 0.25;  // m
constexpr double kReachFactor = 0.995;      // of thigh + shin: the straightest a held leg gets

std::vector<Run> detect_runs(const std::vector<Vec3>& p, double fps, double ref,
                             const CleanupOptions& o) {
  const int n = static_cast<int>(p.size());
  // A loop's contact at either end goes on across the seam: kept however short.
  const auto long_enough = [&](int b, int e) {
    return e - b >= std::max(1, o.min_contact_frames) || (o.wrap && e > b && (b == 0 || e == n));
  };
  std::vector<Run> seeds;
  bool in = false;
  Run cur;
  for (int t = 0; t <= n; ++t) {
    bool keep = false;
    if (t < n) {
      const double speed = horizontal_speed(p, t, fps);
      const double h = p[t][2] - ref;
      keep = in ? (h < o.release_height && speed < o.release_speed)
                : (h < o.contact_height && speed < o.contact_speed);
    }
    if (keep && !in) cur.begin = t;
    if (!keep && in) {
      cur.end = t;
      if (long_enough(cur.begin, cur.end)) seeds.push_back(cur);
    }
    in = keep;
  }
  auto low = [&](int t) { return p[t][2] - ref < o.contact_height; };
  auto seed_mean = [&](const Run& r) {
    Vec3 s{0, 0, 0};
    for (int t = r.begin; t < r.end; ++t) s = s + p[t];
    return (1.0 / (r.end - r.begin)) * s;
  };
  // Each seed with its grown extent; the anchor is where the point is slow (the seed), so a
  // skid is held where the foot comes to rest.
  struct Grown {
    Run run;
    Vec3 sum{0, 0, 0};
    int count = 0;
    int last_seed_end = 0;
  };
  std::vector<Grown> runs_acc;
  for (const Run& seed : seeds) {
    Run r = seed;
    while (r.begin > 0 && low(r.begin - 1)) --r.begin;
    while (r.end < n && low(r.end)) ++r.end;
    const Vec3 m = seed_mean(seed);
    const int len = seed.end - seed.begin;
    if (!runs_acc.empty() && r.begin <= runs_acc.back().run.end) {
      Grown& g = runs_acc.back();
      const Vec3 d = m - (1.0 / g.count) * g.sum;
      if (std::hypot(d[0], d[1]) <= kMaxContactTravel) {  // the same contact
        g.run.end = std::max(g.run.end, r.end);
        g.sum = g.sum + static_cast<double>(len) * m;
        g.count += len;
        g.last_seed_end = seed.end;
        continue;
      }
      // A new contact: the two meet halfway between the seeds.
      const int cut = (g.last_seed_end + seed.begin) / 2;
      g.run.end = cut;
      r.begin = cut;
    }
    runs_acc.push_back({r, static_cast<double>(len) * m, len, seed.end});
  }
  // 5. Only frames the leg can be moved to hold: where the point is within kMaxCorrection of
  //    the anchor (a foot that drags along the floor keeps its decoded path elsewhere).
  std::vector<Run> runs;
  for (const Grown& g : runs_acc) {
    Vec3 anchor = (1.0 / g.count) * g.sum;
    anchor[2] = std::max(anchor[2], o.floor_z);
    int t = g.run.begin;
    while (t < g.run.end) {
      auto near = [&](int k) {
        return std::hypot(p[k][0] - anchor[0], p[k][1] - anchor[1]) <= o.max_hold_shift;
      };
      while (t < g.run.end && !near(t)) ++t;
      const int b = t;
      while (t < g.run.end && near(t)) ++t;
      if (long_enough(b, t)) runs.push_back({b, t, anchor});
    }
  }
  return runs;
}

// The runs cut to the frames where keep(run, t) holds (pieces of at least min_contact_frames).
template <typename Keep>
std::vector<Run> keep_frames(const std::vector<Run>& runs, const CleanupOptions& o, int n,
                             Keep keep) {
  std::vector<Run> out;
  for (const Run& r : runs) {
    int t = r.begin;
    while (t < r.end) {
      while (t < r.end && !keep(r, t)) ++t;
      const int b = t;
      while (t < r.end && keep(r, t)) ++t;
      if (t - b >= std::max(1, o.min_contact_frames) || (o.wrap && t > b && (b == 0 || t == n)))
        out.push_back({b, t, r.anchor});
    }
  }
  return out;
}

// The hold of one point: per frame a weight W in [0, 1] (1 inside a contact, fading to 0 over
// `blend` frames outside it) and the correction C (anchor - position inside; outside, the
// correction at the contact's nearer end, so the point follows its own path shifted).
struct Hold {
  std::vector<double> w;
  std::vector<Vec3> c;
};

Hold hold_of(const std::vector<Run>& runs, const std::vector<Vec3>& p, int blend) {
  const int n = static_cast<int>(p.size());
  std::vector<double> sw(n, 0.0);
  std::vector<Vec3> sc(n, Vec3{0, 0, 0});
  for (const Run& r : runs) {
    for (int t = std::max(0, r.begin - blend); t < std::min(n, r.end + blend); ++t) {
      const int d = t < r.begin ? r.begin - t : (t >= r.end ? t - r.end + 1 : 0);
      const double w = d == 0 ? 1.0 : smoothstep(1.0 - static_cast<double>(d) / (blend + 1));
      if (w <= 0) continue;
      const Vec3 c = r.anchor - p[std::clamp(t, r.begin, r.end - 1)];
      sw[t] += w;
      sc[t] = sc[t] + w * c;
    }
  }
  Hold h;
  h.w.assign(n, 0.0);
  h.c.assign(n, Vec3{0, 0, 0});
  for (int t = 0; t < n; ++t) {
    if (sw[t] <= 0) continue;
    h.w[t] = std::min(1.0, sw[t]);
    h.c[t] = (1.0 / sw[t]) * sc[t];
  }
  // Inside a contact only its own anchor counts (a neighbour's fade does not pull it away).
  for (const Run& r : runs)
    for (int t = r.begin; t < r.end; ++t) {
      h.w[t] = 1.0;
      h.c[t] = r.anchor - p[t];
    }
  return h;
}

Vec3 normalized(const Vec3& v) {
  const double l = motion::norm(v);
  return l > 1e-12 ? (1.0 / l) * v : Vec3{0, 0, 0};
}

// Two-bone IK of one leg at one frame: turns the hip and knee so the ankle reaches `target`,
// keeping the bone lengths and the knee on the side it bent to (its bending plane turns with
// the leg). Returns where the ankle ended (the target, or the nearest reachable point).
Vec3 solve_leg(FrameRotations& g, const std::array<Vec3, kNumJoints>& off, const Vec3& pelvis,
               int side, const Vec3& target, double reach) {
  const int hip = kHip[side], knee = kKnee[side], ankle = kAnkle[side];
  const Vec3 H = pelvis + g[0] * off[hip];
  const Vec3 K0 = H + g[hip] * off[knee];
  const Vec3 A0 = K0 + g[knee] * off[ankle];
  const double l1 = motion::norm(off[knee]), l2 = motion::norm(off[ankle]);
  Vec3 d = target - H;
  double dist = motion::norm(d);
  if (dist < 1e-9) return A0;
  const Vec3 dh = (1.0 / dist) * d;
  dist = std::clamp(dist, std::abs(l1 - l2) + 1e-4, reach);
  // The pole: the decoded knee's offset from the hip-ankle line; forward when it is straight.
  Vec3 pole = (K0 - H) - dot(K0 - H, dh) * dh;
  if (motion::norm(pole) < 1e-4 * l1) {
    const Vec3 fwd = g[0] * Vec3{0, -1, 0};  // the figure faces -Y in the rest pose
    pole = fwd - dot(fwd, dh) * dh;
    if (motion::norm(pole) < 1e-9) return A0;
  }
  const Vec3 ph = normalized(pole);
  const double ca = std::clamp((l1 * l1 + dist * dist - l2 * l2) / (2 * l1 * dist), -1.0, 1.0);
  const double sa = std::sqrt(std::max(0.0, 1 - ca * ca));
  const Vec3 K1 = H + l1 * (ca * dh + sa * ph);
  const Vec3 A1 = H + dist * dh;
  const Vec3 u0 = normalized(K0 - H), u1 = normalized(K1 - H);
  const Vec3 n0 = normalized(cross(u0, A0 - K0)), n1 = normalized(cross(u1, A1 - K1));
  Mat3 q1;
  if (motion::norm(n0) > 0.5 && motion::norm(n1) > 0.5) {
    q1 = motion::best_fit_rotation({u0, n0}, {u1, n1});
  } else {
    q1 = motion::shortest_arc(u0, u1);
  }
  g[hip] = q1 * g[hip];
  const Mat3 q2 = motion::shortest_arc(q1 * (A0 - K0), A1 - K1);
  g[knee] = q2 * q1 * g[knee];
  return A1;
}

void clean_feet(Body& b, double fps, const CleanupOptions& o, CleanupReport& rep) {
  const int n = static_cast<int>(b.globals.size());
  if (n < 2) return;
  const int blend = std::max(1, static_cast<int>(std::lround(o.blend_s * fps)));
  auto positions = [&]() { return motion::skeleton_positions(b.globals, b.trans, b.offsets); };
  const std::vector<double> before = positions();

  // 1. Raise the root where the body is below the floor.
  std::vector<double> need(n, 0.0);
  for (int t = 0; t < n; ++t) {
    double lo = INFINITY;
    for (int j = 0; j < kNumJoints; ++j) lo = std::min(lo, joint_at(before, t, j)[2]);
    need[t] = std::max(0.0, o.floor_z - lo);
  }
  std::vector<double> dz(n, 0.0);
  if (*std::max_element(need.begin(), need.end()) > 0) dz = envelope(need, blend);
  for (int t = 0; t < n; ++t) b.trans[3 * t + 2] += dz[t];
  const std::vector<double> dz_up_only = dz;
  std::vector<double> joints = positions();

  // How far each leg reaches (hip to ankle), at its straightest.
  std::array<double, 2> reach{};
  for (int s = 0; s < 2; ++s)
    reach[s] =
        kReachFactor * (motion::norm(b.offsets[kKnee[s]]) + motion::norm(b.offsets[kAnkle[s]]));

  // 2. Contacts of each heel and toe; the ankle and toe targets.
  const double drop = std::max(0.0, -b.offsets[kToe[0]][2]);  // ankle above toe, rest pose
  std::array<std::vector<Vec3>, 2> ankle_target, toe_target;
  std::array<std::vector<char>, 2> held;
  std::array<std::vector<double>, 2> hold_weight;  // max of the heel's and toe's hold weights
  std::array<std::vector<double>, 2> heel_weight;
  std::array<double, 2> toe_refs{};
  for (int s = 0; s < 2; ++s) {
    std::vector<Vec3> heel(n), toe(n);
    std::vector<double> hz(n), tz(n);
    for (int t = 0; t < n; ++t) {
      heel[t] = joint_at(joints, t, kAnkle[s]);
      toe[t] = joint_at(joints, t, kToe[s]);
      hz[t] = heel[t][2];
      tz[t] = toe[t][2];
    }
    // Planted heights: a low quantile of each path, within a planted foot's range.
    const double toe_ref = std::clamp(quantile(tz, 0.1), o.floor_z, o.floor_z + 0.04);
    const double heel_ref = std::clamp(quantile(hz, 0.1), o.floor_z, o.floor_z + 0.04 + drop);
    // Only frames where the leg reaches the hold: the ankle's target (the heel's anchor, or the
    // ankle moved with the toe to the toe's anchor) within the leg's reach of the hip.
    const double foot_len = motion::norm(b.offsets[kToe[s]]);
    auto reachable = [&](const Vec3& ankle, int t) {
      return motion::norm(ankle - joint_at(joints, t, kHip[s])) <= reach[s];
    };
    const int n_frames = static_cast<int>(heel.size());
    const auto heel_runs = keep_frames(detect_runs(heel, fps, heel_ref, o), o, n_frames,
                                       [&](const Run& r, int t) { return reachable(r.anchor, t); });
    auto toe_runs = keep_frames(
        detect_runs(toe, fps, toe_ref, o), o, n_frames,
        [&](const Run& r, int t) { return reachable(heel[t] + (r.anchor - toe[t]), t); });
    // Where a toe's contact overlaps a heel's, its anchor is put a foot's length from the
    // heel's anchor (each is a mean over its own frames, so they need not be), on the line
    // between them: the rigid foot then reaches both.
    for (Run& tr : toe_runs) {
      const Run* best = nullptr;
      int best_overlap = 0;
      for (const Run& hr : heel_runs) {
        const int ov = std::min(tr.end, hr.end) - std::max(tr.begin, hr.begin);
        if (ov > best_overlap) best_overlap = ov, best = &hr;
      }
      if (best == nullptr) continue;
      const Vec3 dir = normalized(tr.anchor - best->anchor);
      const Vec3 fixed = best->anchor + foot_len * dir;
      if (motion::norm(dir) > 0.5 && fixed[2] >= o.floor_z) tr.anchor = fixed;
    }
    rep.contacts += static_cast<int>(heel_runs.size() + toe_runs.size());
    std::vector<char> contact(n, 0);
    for (const std::vector<Run>* runs :
         {&heel_runs, static_cast<const std::vector<Run>*>(&toe_runs)})
      for (const Run& r : *runs) {
        ContactSpan c;
        c.joint = runs == &heel_runs ? kAnkle[s] : kToe[s];
        c.begin = r.begin;
        c.end = r.end;
        for (int k = 0; k < 3; ++k) c.anchor[k] = r.anchor[k];
        rep.spans.push_back(c);
        std::fill(contact.begin() + r.begin, contact.begin() + r.end, 1);
      }
    const Hold hh = hold_of(heel_runs, heel, blend), th = hold_of(toe_runs, toe, blend);
    ankle_target[s].resize(n);
    toe_target[s].resize(n);
    held[s].assign(n, 0);
    hold_weight[s].assign(n, 0.0);
    heel_weight[s].assign(n, 0.0);
    toe_refs[s] = toe_ref;
    int in_contact = 0;
    for (int t = 0; t < n; ++t) {
      in_contact += contact[t];
      if (hh.w[t] <= 0 && th.w[t] <= 0) continue;
      held[s][t] = 1;
      hold_weight[s][t] = std::max(hh.w[t], th.w[t]);
      heel_weight[s][t] = hh.w[t];
      // The heel's hold first; where the heel is free, the toe's moves the whole foot.
      const Vec3 a_off = hh.w[t] * hh.c[t] + (1 - hh.w[t]) * th.w[t] * th.c[t];
      const Vec3 t_off = th.w[t] * th.c[t] + (1 - th.w[t]) * a_off;
      ankle_target[s][t] = heel[t] + a_off;
      toe_target[s][t] = toe[t] + t_off;
      // The foot is rigid: with the toe held and the heel not, the ankle goes on the sphere of
      // the foot's length about the toe's target (where the two holds meet, their targets need
      // not be a foot apart), by the toe's weight times the heel's freedom. A held heel stays;
      // the foot then points at the toe's target (step 4).
      const double wt = hh.w[t] < 1 ? th.w[t] : 0.0;
      if (wt > 0) {
        const Vec3 away = normalized(ankle_target[s][t] - toe_target[s][t]);
        if (motion::norm(away) > 0.5) {
          const Vec3 on = toe_target[s][t] + foot_len * away;
          ankle_target[s][t] = ankle_target[s][t] + wt * (on - ankle_target[s][t]);
        }
      }
    }
    rep.contact_fraction[s] = static_cast<double>(in_contact) / n;
  }

  // 3. Lower the root where a held foot is out of the leg's reach.
  std::vector<double> down(n, 0.0);
  for (int s = 0; s < 2; ++s) {
    const double r = reach[s];
    for (int t = 0; t < n; ++t) {
      if (!held[s][t]) continue;
      const Vec3 d = ankle_target[s][t] - joint_at(joints, t, kHip[s]);
      if (motion::norm(d) <= r) continue;
      const double xy = std::hypot(d[0], d[1]);
      if (xy >= r) continue;  // too far sideways: lowering cannot help, IK stretches
      down[t] = std::min(o.max_root_drop, std::max(down[t], -d[2] - std::sqrt(r * r - xy * xy)));
    }
  }
  if (o.max_root_drop > 0 && *std::max_element(down.begin(), down.end()) > 0) {
    const auto env = envelope(down, blend);
    for (int t = 0; t < n; ++t) {
      b.trans[3 * t + 2] -= env[t];
      dz[t] -= env[t];
    }
  }
  for (int t = 0; t < n; ++t)
    rep.max_root_shift_cm = std::max(rep.max_root_shift_cm, 100 * std::abs(dz[t]));

  // Where joint j of a free foot is now: decoded, moved with the root since step 2 (<= 0).
  auto free_joint = [&](int t, int j) {
    return joint_at(joints, t, j) + Vec3{0, 0, dz[t] - dz_up_only[t]};
  };
  // Raises foot s at frame t by `lift` m; a free foot becomes held where it is now.
  auto lift_foot = [&](int s, int t, double lift) {
    if (!held[s][t]) {
      ankle_target[s][t] = free_joint(t, kAnkle[s]);
      toe_target[s][t] = free_joint(t, kToe[s]);
      held[s][t] = 1;
    }
    ankle_target[s][t][2] += lift;
    toe_target[s][t][2] += lift;
  };

  // 3b. No foot below the floor: where an ankle or toe would end under it (a free foot after
  // the root went down, a held one whose blend dips), the foot is lifted, smoothly over time.
  for (int s = 0; s < 2; ++s) {
    std::vector<double> lift_need(n, 0.0);
    for (int t = 0; t < n; ++t) {
      const double za = held[s][t] ? ankle_target[s][t][2] : free_joint(t, kAnkle[s])[2];
      const double zt = held[s][t] ? toe_target[s][t][2] : free_joint(t, kToe[s])[2];
      // Under a held heel a low toe is pitched up about the ankle instead (step 4).
      const bool toe_pitches = held[s][t] && heel_weight[s][t] >= 1;
      lift_need[t] = std::max(0.0, o.floor_z - (toe_pitches ? za : std::min(za, zt)));
    }
    if (*std::max_element(lift_need.begin(), lift_need.end()) <= 0) continue;
    const auto lift = envelope(lift_need, blend);
    for (int t = 0; t < n; ++t) {
      // A fully held foot stays on its anchors (on the floor; a low toe is pitched up).
      if (lift[t] <= 0 || hold_weight[s][t] >= 1) continue;
      lift_foot(s, t, lift[t]);
    }
  }

  // 3c. Swing clearance (CleanupOptions::clearance): a toe that is not held but skims the
  // floor faster than release_speed (a decoded foot often skids in at floor level well before
  // it comes to rest) is raised to contact_height + 1 cm above its planted height, smoothly;
  // the lift ends where the contact begins (the foot is set down where it comes to rest).
  if (o.clearance) {
    for (int s = 0; s < 2; ++s) {
      std::vector<Vec3> path(n);
      for (int t = 0; t < n; ++t) path[t] = held[s][t] ? toe_target[s][t] : free_joint(t, kToe[s]);
      const double clear = toe_refs[s] + o.contact_height + 0.01;
      std::vector<double> need(n, 0.0);
      for (int t = 0; t < n; ++t) {
        if (hold_weight[s][t] >= 1) continue;
        if (horizontal_speed(path, t, fps) > o.release_speed)
          need[t] = std::max(0.0, clear - path[t][2]);
      }
      if (*std::max_element(need.begin(), need.end()) <= 0) continue;
      const auto env = envelope(need, std::max(1, blend / 2));
      for (int t = 0; t < n; ++t) {
        if (hold_weight[s][t] >= 1 || env[t] <= 0) continue;
        lift_foot(s, t, env[t]);
        rep.lifted_frames += 1;
      }
    }
  }

  // 4. IK, and the foot turned so a held toe stays on its anchor.
  for (int t = 0; t < n; ++t) {
    const Vec3 pelvis{b.trans[3 * t], b.trans[3 * t + 1], b.trans[3 * t + 2]};
    for (int s = 0; s < 2; ++s) {
      if (!held[s][t]) continue;
      FrameRotations& g = b.globals[t];
      const Vec3 a = solve_leg(g, b.offsets, pelvis, s, ankle_target[s][t], reach[s]);
      // The foot's direction as planned from the ankle's target (where the IK fell short, the
      // foot keeps that direction rather than tipping towards the toe's target), pitched up
      // where the toe would end below the floor.
      const Vec3 v = g[kAnkle[s]] * b.offsets[kToe[s]];
      const double len = motion::norm(v);
      Vec3 dir = normalized(toe_target[s][t] - ankle_target[s][t]);
      if (len > 1e-9 && motion::norm(dir) > 0.5 && a[2] + len * dir[2] < o.floor_z) {
        const double dzn = std::clamp((o.floor_z - a[2]) / len, -1.0, 1.0);
        const double h = std::sqrt(std::max(0.0, 1 - dzn * dzn));
        const double hxy = std::hypot(dir[0], dir[1]);
        dir = hxy > 1e-9 ? Vec3{dir[0] / hxy * h, dir[1] / hxy * h, dzn} : Vec3{0, 0, dzn};
      }
      const Mat3 q = motion::norm(dir) > 0.5 ? motion::shortest_arc(v, dir) : Mat3::identity();
      g[kAnkle[s]] = q * g[kAnkle[s]];
      g[kToe[s]] = q * g[kToe[s]];
    }
  }

  const std::vector<double> after = positions();
  for (int t = 0; t < n; ++t) {
    bool changed = dz[t] != 0;
    for (int s = 0; s < 2; ++s) {
      changed = changed || held[s][t];
      for (int j : {kAnkle[s], kToe[s]})
        rep.max_foot_shift_cm =
            std::max(rep.max_foot_shift_cm,
                     100 * motion::norm(joint_at(after, t, j) - joint_at(before, t, j)));
    }
    rep.changed_frames += changed ? 1 : 0;
  }
}

}  // namespace

CleanupReport clean_motion(Motion& motion, const CleanupOptions& options) {
  motion.validate();
  CleanupReport rep;
  if (motion.n_frames < 1 || (!options.one_skeleton && !options.feet)) return rep;
  if (!(options.blend_s >= 0) || !(options.contact_height >= 0) ||
      !(options.release_height >= options.contact_height) || !(options.contact_speed >= 0) ||
      !(options.release_speed >= options.contact_speed) || !std::isfinite(options.floor_z) ||
      !(options.rotation_smoothing >= 0 && options.rotation_smoothing <= 0.5) ||
      !(options.max_hold_shift >= 0) || !(options.max_root_drop >= 0))
    throw_invalid(
        "clean-up options: need 0 <= contact_height <= release_height, 0 <= "
        "contact_speed <= release_speed, blend_s >= 0, a finite floor_z, "
        "rotation_smoothing in [0, 0.5], max_hold_shift >= 0 and max_root_drop >= 0");
  rep.bone_length_variation_cm =
      100 * motion::max_bone_length_range(motion.joints, motion.n_frames);
  if (options.bone_lengths)
    for (int j = 1; j < kNumJoints; ++j)
      if (!std::isfinite((*options.bone_lengths)[j]) || !((*options.bone_lengths)[j] >= 0))
        throw_invalid("clean-up options: bone_lengths[" + std::to_string(j) +
                      "] must be a finite length >= 0");
  Body body = one_skeleton(motion, options.skeleton, options.rotation_smoothing,
                           options.bone_lengths, options.wrap);
  rep.one_skeleton = true;
  const auto fk = motion::skeleton_positions(body.globals, body.trans, body.offsets);
  for (int t = 0; t < motion.n_frames; ++t)
    for (int j = 0; j < kNumJoints; ++j)
      rep.skeleton_change_cm =
          std::max(rep.skeleton_change_cm,
                   100 * motion::norm(joint_at(fk, t, j) - joint_at(motion.joints, t, j)));
  if (options.feet) {
    clean_feet(body, motion.fps, options, rep);
    rep.feet = true;
  }
  write_back(body, motion);
  return rep;
}

}  // namespace stmc
