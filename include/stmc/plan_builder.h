// From a timeline to its plan: the reference's process_timeline (src/stmc.py; spec §2).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "stmc/plan.h"
#include "stmc/timeline.h"

namespace stmc {

namespace core {
class PyRandom;
}

struct PlanOptions {
  double overlap_s = kDefaultOverlapSeconds;  // l = int(fps * overlap_s) frames
  bool extend = true;                         // STMC: true; SINC: false
  bool uncond = true;                         // STMC: true; SINC: false
  bool enumerate_alternatives = true;         // fill Plan::alternatives for tie plans
  int max_alternatives = 64;                  // cap on the cartesian product of tie choices
  // Long texts: a text interval longer than this many frames is denoised as consecutive pieces
  // of the same text, each at most this long, stitched at each cut like an STMC transition (an
  // unconditional crop over the l-frame overlap is subtracted; DiffCollage). 0: never (the
  // reference, which denoises every text as one crop). See max_text_frames() below.
  int max_text_frames = 0;

  static PlanOptions stmc(double overlap_s = kDefaultOverlapSeconds) {
    return {overlap_s, true, true};
  }
  static PlanOptions sinc(double overlap_s = kDefaultOverlapSeconds) {
    return {overlap_s, false, false};
  }
};

// The reference's random.shuffle(candidates) inside sinc_heuristic: called for every
// sub-interval whose candidate list (its legs texts if any, else all its texts) has >= 2
// entries, in time order; the first entry after the stable sort by body-part count (descending)
// becomes the base.
class TieBreaker {
 public:
  virtual ~TieBreaker() = default;
  virtual void shuffle(std::vector<int>& candidates) = 0;
};

// Python's global `random` stream: random.seed(seed) once, then the stream continues across
// every timeline planned with this object (generate_mtt.py: seed 1234, then all 500 timelines).
class PythonTieBreaker final : public TieBreaker {
 public:
  explicit PythonTieBreaker(int64_t seed = 1234);
  ~PythonTieBreaker() override;
  void shuffle(std::vector<int>& candidates) override;

 private:
  std::unique_ptr<core::PyRandom> rng_;
};

// No shuffle: among tied candidates the lowest text index wins (golden sampling cases).
class LowestIndexTieBreaker final : public TieBreaker {
 public:
  void shuffle(std::vector<int>&) override {}
};

enum class TieRule { kPython, kLowestIndex };
std::unique_ptr<TieBreaker> make_tie_breaker(TieRule rule, int64_t seed = 1234);

// l = int(fps * overlap_s); rejects a negative, non-finite or too large overlap.
int overlap_frames(double overlap_s, double fps = kDefaultFps);

// The longest text interval one crop denoises: the models' training length (their crops were
// 2-10 s: the reference's HumanML3D filter, the shipped model's data.crop_max_s), so a text
// longer than kMaxTextSeconds is cut into pieces (PlanOptions::max_text_frames).
inline constexpr double kMaxTextSeconds = 10.0;
// PlanOptions::max_text_frames for a model whose positional table holds `crop_capacity` motion
// frames per crop (0: unbounded): int(fps * max_text_s), lowered so that a piece with its
// overlap extension (l frames) fits the table. Throws Error(kInvalidInput) when not even one
// frame fits, or max_text_s is not finite and positive.
int max_text_frames(double fps, int overlap_frames, int crop_capacity = 0,
                    double max_text_s = kMaxTextSeconds);

// Validates the timeline (validate_timeline), then plans it. Throws Error(kInvalidInput) for
// inputs the reference fails on (e.g. an interval boundary where no body part changes).
// `id` and `source` of the plan are left for the caller (build_plans sets them).
Plan build_plan(const Timeline& timeline, const PlanOptions& options, TieBreaker& ties);
// The same on texts already in frames (what process_timeline receives). `where` labels messages.
Plan build_plan_from_frames(const std::vector<PlanText>& texts, const PlanOptions& options,
                            TieBreaker& ties, const Timeline* origin = nullptr);

// Plans every timeline in order with one tie breaker (the stream continues), setting id (index)
// and source (timeline.source). Rejects an empty list.
std::vector<Plan> build_plans(const std::vector<Timeline>& timelines, const PlanOptions& options,
                              TieBreaker& ties);

}  // namespace stmc
