#include "eval/motion_diagnostics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "eval/motion_metrics.h"
#include "motion/rest_pose.h"

namespace stmc::eval {

namespace {

constexpr int kFeet[4] = {7, 8, 10, 11};  // ankles and toes
constexpr double kStandingSpeed = 0.1;    // m/s: pelvis and both feet slower than this

double z_at(const Motion& m, int t, int j) {
  return m.joints[(static_cast<size_t>(t) * kNumJoints + j) * 3 + 2];
}

double hspeed(const Motion& m, int t, int j) {
  const double* a = &m.joints[(static_cast<size_t>(t) * kNumJoints + j) * 3];
  const double* b = &m.joints[(static_cast<size_t>(t - 1) * kNumJoints + j) * 3];
  return std::hypot(a[0] - b[0], a[1] - b[1]) * m.fps;
}

nlohmann::json num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

std::string fmt(double v, const char* f) {
  if (!std::isfinite(v)) return "–";
  char buf[32];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

}  // namespace

MotionDiagnostics diagnose_motion(const Motion& m, const Timeline& timeline,
                                  const CleanupReport* cleanup) {
  m.validate();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  MotionDiagnostics d;
  const JointsView v{m.joints.data(), m.n_frames, kNumJoints};
  const FootSkating s = foot_skating(v, m.fps);
  d.skating_cm_s = s.speed_cm_s;
  d.sliding_ratio = s.contact_pairs > 0 ? s.sliding_ratio : nan;
  const FloorPenetration pen = floor_penetration(v);
  d.penetration_cm = pen.deepest_cm;
  d.penetration_mean_cm = pen.mean_cm;
  double float_sum = 0;
  for (int t = 1; t < m.n_frames; ++t) {
    bool standing = hspeed(m, t, 0) < kStandingSpeed;
    double foot_lo = INFINITY;
    for (int j : kFeet) {
      standing = standing && hspeed(m, t, j) < kStandingSpeed;
      foot_lo = std::min(foot_lo, z_at(m, t, j));
    }
    if (standing) {
      float_sum += 100 * std::max(0.0, foot_lo);
      ++d.standing_frames;
    }
  }
  d.floating_cm = d.standing_frames > 0 ? float_sum / d.standing_frames : nan;
  d.cleaned = cleanup != nullptr;
  if (cleanup != nullptr) d.cleanup = *cleanup;
  d.bone_length_variation_cm = cleanup != nullptr
                                   ? cleanup->bone_length_variation_cm
                                   : 100 * motion::max_bone_length_range(m.joints, m.n_frames);

  const std::vector<PlanText> texts = timeline_frame_texts(timeline);
  std::vector<std::pair<int, int>> iv;
  for (const PlanText& t : texts) iv.emplace_back(t.start, t.end);
  for (int p : interior_boundaries(iv, m.n_frames)) {
    SeamDiagnostic sd;
    sd.frame = p;
    sd.time_s = p / m.fps;
    sd.peak_jerk = seam_peak_jerk(v, {p}, m.fps);
    sd.transition_cm = transition_distance_at(v, p);
    d.seams.push_back(sd);
  }
  for (size_t i = 0; i < timeline.intervals.size(); ++i) {
    const TimelineInterval& in = timeline.intervals[i];
    PromptDiagnostic pd;
    pd.text = in.text;
    pd.track = in.track;
    pd.start_s = in.start;
    pd.end_s = in.end;
    pd.score = nan;
    pd.percentile = nan;
    d.prompts.push_back(pd);
  }
  return d;
}

std::string diagnostics_summary(const MotionDiagnostics& d) {
  std::string s = "skating " + fmt(d.skating_cm_s, "%.1f") + " cm/s, floor penetration " +
                  fmt(d.penetration_cm, "%.1f") + " cm, " +
                  (d.standing_frames > 0 ? "floating " + fmt(d.floating_cm, "%.1f") + " cm"
                                         : std::string("never standing still"));
  const SeamDiagnostic* worst = nullptr;
  for (const SeamDiagnostic& sd : d.seams)
    if (worst == nullptr || sd.peak_jerk > worst->peak_jerk) worst = &sd;
  if (worst != nullptr)
    s += ", worst seam at " + fmt(worst->time_s, "%.2f") + " s (jerk " +
         fmt(worst->peak_jerk, "%.0f") + " m/s³)";
  const PromptDiagnostic* weakest = nullptr;
  for (const PromptDiagnostic& p : d.prompts)
    if (std::isfinite(p.percentile) && (weakest == nullptr || p.percentile < weakest->percentile))
      weakest = &p;
  if (weakest != nullptr)
    s += ", weakest prompt \"" + weakest->text + "\" (percentile " +
         fmt(weakest->percentile, "%.0f") + ")";
  s += ", decoded bones vary by " + fmt(d.bone_length_variation_cm, "%.1f") + " cm";
  if (d.cleaned && d.cleanup.feet)
    s += "; clean-up held " + std::to_string(d.cleanup.contacts) + " foot contacts (feet moved " +
         fmt(d.cleanup.max_foot_shift_cm, "%.1f") + " cm at most)";
  else if (!d.cleaned)
    s += "; no clean-up";
  return s;
}

nlohmann::json diagnostics_json(const MotionDiagnostics& d) {
  nlohmann::json seams = nlohmann::json::array();
  for (const SeamDiagnostic& sd : d.seams)
    seams.push_back({{"frame", sd.frame},
                     {"time_s", sd.time_s},
                     {"peak_jerk", num(sd.peak_jerk)},
                     {"transition_cm", num(sd.transition_cm)},
                     {"weak", std::isfinite(sd.peak_jerk) && sd.peak_jerk > kWeakSeamJerk}});
  nlohmann::json prompts = nlohmann::json::array();
  for (const PromptDiagnostic& p : d.prompts)
    prompts.push_back(
        {{"text", p.text},
         {"track", p.track},
         {"start_s", p.start_s},
         {"end_s", p.end_s},
         {"score", num(p.score)},
         {"percentile", num(p.percentile)},
         {"reference_clips", p.reference_clips},
         {"weak", std::isfinite(p.percentile) && p.percentile < kWeakPromptPercentile}});
  nlohmann::json j = {{"foot_skating_cm_s", num(d.skating_cm_s)},
                      {"sliding_ratio", num(d.sliding_ratio)},
                      {"floor_penetration_cm", num(d.penetration_cm)},
                      {"floor_penetration_mean_cm", num(d.penetration_mean_cm)},
                      {"floating_cm", num(d.floating_cm)},
                      {"standing_frames", d.standing_frames},
                      {"bone_length_variation_cm", num(d.bone_length_variation_cm)},
                      {"seams", seams},
                      {"prompts", prompts},
                      {"weak_seam_jerk", kWeakSeamJerk},
                      {"weak_prompt_percentile", kWeakPromptPercentile}};
  if (d.cleaned) {
    const CleanupReport& c = d.cleanup;
    j["cleanup"] = {{"one_skeleton", c.one_skeleton},
                    {"feet", c.feet},
                    {"skeleton_change_cm", num(c.skeleton_change_cm)},
                    {"contacts", c.contacts},
                    {"contact_fraction", {num(c.contact_fraction[0]), num(c.contact_fraction[1])}},
                    {"max_foot_shift_cm", num(c.max_foot_shift_cm)},
                    {"max_root_shift_cm", num(c.max_root_shift_cm)},
                    {"changed_frames", c.changed_frames},
                    {"lifted_frames", c.lifted_frames}};
    nlohmann::json spans = nlohmann::json::array();
    static const char* kNames[12] = {
        "", "", "", "", "", "", "", "left_ankle", "right_ankle", "", "left_foot", "right_foot"};
    for (const ContactSpan& sp : c.spans)
      spans.push_back({{"joint", sp.joint >= 0 && sp.joint < 12 ? kNames[sp.joint] : "?"},
                       {"joint_index", sp.joint},
                       {"begin_frame", sp.begin},
                       {"end_frame", sp.end},
                       {"anchor", {sp.anchor[0], sp.anchor[1], sp.anchor[2]}}});
    j["cleanup"]["contact_spans"] = spans;
  } else {
    j["cleanup"] = nullptr;
  }
  return j;
}

}  // namespace stmc::eval
