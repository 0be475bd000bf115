// The evaluator's text-motion score of each prompt of a result, read as a percentile against
// ground truth (docs/cleanup.md#diagnostics): a calibration file holds, for every caption of the
// dataset's test clips, the evaluator's embedding of the caption and its score with its own
// clip. A prompt's score is the cosine of its text and its crop of the motion; its percentile is
// the share of the kReferenceClips most similar captions' scores below it.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "eval/motion_diagnostics.h"
#include "stmc/motion.h"
#include "stmc/timeline.h"

namespace stmc::evaluator {

inline constexpr const char* kCalibrationKind = "evaluator-calibration";
inline constexpr const char* kShippedCalibration = "models/evaluator-calibration.safetensors";
inline constexpr int kReferenceClips = 50;
inline constexpr int kMaxScoredFrames = 200;  // 10 s at 20 fps: longer prompts, several windows

// Writes the calibration of `evaluator_path` from the test clips of the dataset in `data_dir`
// (atomically); returns the number of captions.
int write_calibration(const std::string& data_dir, const std::string& evaluator_path,
                      const std::string& out_path);

class PromptScorer {
 public:
  // Errors (Error(kInvalidInput)) name the file; the calibration must be of this evaluator
  // (its byte size and name are checked).
  static PromptScorer load(const std::string& evaluator_path, const std::string& calibration_path);
  PromptScorer(PromptScorer&&) noexcept;
  PromptScorer& operator=(PromptScorer&&) noexcept;
  ~PromptScorer();
  // Fills d.prompts[i].score / percentile / reference_clips for the timeline's intervals (in
  // order; d.prompts from diagnose_motion).
  void score(const Motion& motion, const Timeline& timeline, eval::MotionDiagnostics& d) const;

  struct Impl;

 private:
  explicit PromptScorer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The shipped scorer's files (env STMC_EVALUATOR / STMC_CALIBRATION, else beside the shipped
// models); empty strings when not found.
std::string default_calibration_path();

// The shipped scorer (default_evaluator_model() + default_calibration_path()), or nullopt when
// there is no calibration or it does not load; `problem` then says why (empty when there is
// simply none).
std::optional<PromptScorer> load_shipped_prompt_scorer(std::string* problem);

}  // namespace stmc::evaluator
