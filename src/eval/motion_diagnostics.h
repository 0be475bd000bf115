// Diagnostics of one result (docs/cleanup.md): what a user reads to judge a motion. Foot skating,
// floor penetration, feet floating while standing, the peak jerk at each seam, the decoded bone
// lengths' variation and, when an evaluator scores it, each prompt's text-motion score.
// Torch-free: the evaluator's scores are filled in by the caller (evaluator/prompt_scores.h).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "stmc/cleanup.h"
#include "stmc/motion.h"
#include "stmc/timeline.h"

namespace stmc::eval {

struct SeamDiagnostic {
  int frame = 0;
  double time_s = 0;
  double peak_jerk = 0;      // m/s³ (seam_peak_jerk at this seam alone)
  double transition_cm = 0;  // transition distance at the seam
};

struct PromptDiagnostic {
  std::string text;
  int track = 0;
  double start_s = 0, end_s = 0;
  // The evaluator's cosine of text and motion crop, and its percentile among the scores of
  // ground-truth clips of the most similar texts; NaN when no evaluator scored it.
  double score = 0;
  double percentile = 0;
  int reference_clips = 0;  // how many ground-truth scores the percentile is taken over
};

struct MotionDiagnostics {
  double skating_cm_s = 0;         // eval::foot_skating (NaN: the feet never touch the floor)
  double sliding_ratio = 0;        // share of contact pairs faster than 10 cm/s
  double penetration_cm = 0;       // deepest joint below the floor (z = 0), 0 when none
  double penetration_mean_cm = 0;  // the lowest joint's depth below the floor, mean over frames
  double floating_cm = 0;          // standing frames: mean height of the lower foot above the floor
  int standing_frames = 0;
  double bone_length_variation_cm = 0;  // of the motion as decoded (before one skeleton)
  std::vector<SeamDiagnostic> seams;
  std::vector<PromptDiagnostic> prompts;
  bool cleaned = false;
  CleanupReport cleanup;
};

// `cleanup`: the report of the clean-up that made `motion` (nullptr: the motion as decoded;
// its bone-length variation is then measured on `motion` itself).
MotionDiagnostics diagnose_motion(const Motion& motion, const Timeline& timeline,
                                  const CleanupReport* cleanup);

// One line for the generate summary: "skating 4.1 cm/s, floor 0.0 cm, ...".
std::string diagnostics_summary(const MotionDiagnostics& d);
// The `--report` file's and the API's "diagnostics" object (docs/cleanup.md lists the fields).
nlohmann::json diagnostics_json(const MotionDiagnostics& d);

// Where the result is weak, for marks on the timeline: seams with a peak jerk above
// `jerk_limit` m/s³ and prompts below the `percentile_limit`-th percentile.
inline constexpr double kWeakSeamJerk = 500.0;  // 5x the MTT ground truth's 101 m/s³
inline constexpr double kWeakPromptPercentile = 10.0;

}  // namespace stmc::eval
