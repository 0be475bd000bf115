// The plan of one timeline: the reference's process_timeline output (spec §2, golden README §2).
// All times are frames, half-open [start, end). Per-body-part arrays are indexed by BodyPart.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "stmc/body_parts.h"

namespace stmc {

struct Timeline;

struct FrameSpan {
  int start = 0;
  int end = 0;
  int length() const { return end - start; }
  bool operator==(const FrameSpan& o) const { return start == o.start && end == o.end; }
};

// One text interval in frames after the shift to 0 (file order).
struct PlanText {
  std::string text;
  int start = 0;
  int end = 0;
  BodyPartSet bodyparts = 0;
};

// One entry of a per-body-part timeline: text `text_index` drives the part during `span`.
struct BpSegment {
  int text_index = 0;
  FrameSpan span;
};

// x0[out, bp features] (+)= crop[index][crop, bp features]   (IntervalInfo in the reference).
struct CropInfo {
  int index = 0;  // into Plan::all_intervals
  FrameSpan out;
  FrameSpan crop;
};

// A sub-interval where the base text was chosen at random among equal-sized candidates.
struct TieSite {
  FrameSpan subinterval;
  int subinterval_index = 0;
  bool legs_branch = false;     // "legs" / "no-legs"
  std::vector<int> candidates;  // text indices
  int chosen = 0;               // the text index our tie rule picked
};

struct PlanAlternative;

template <typename T>
using PerBodyPart = std::array<T, kNumBodyParts>;

struct Plan {
  // Which timeline this is (golden "id", "source"): its index in the file, or a name when
  // `id_label` is set (the golden example plans use the file name), and the file.
  int id = 0;
  std::string id_label;
  std::string source;
  // The timeline as written, when the plan was made by plan_generation (Engine::plan): its
  // constraints (loop, keyframes, waypoints; docs/editing.md) are applied when it is sampled.
  // Null for plans built directly (build_plan), which sample without constraints.
  std::shared_ptr<const Timeline> timeline;

  int overlap_frames = 0;  // l = int(fps * overlap_s)
  int overlap_left = 0;    // l / 2
  int overlap_right = 0;   // l - l / 2
  bool extend = true;      // STMC: true; SINC: false
  bool uncond = true;      // STMC: true; SINC: false
  int max_t = 0;           // output length in frames

  std::vector<PlanText> original;   // file order
  std::vector<FrameSpan> extended;  // per text
  PerBodyPart<std::vector<BpSegment>> original_bp_timeline;
  PerBodyPart<std::vector<BpSegment>> bp_timeline;
  PerBodyPart<std::vector<CropInfo>> bp_info;             // added
  PerBodyPart<std::vector<CropInfo>> bp_trans_info;       // subtracted (empty when !uncond)
  PerBodyPart<std::vector<CropInfo>> bp_trans_info_lerp;  // SINC-lerp windows, always computed
  std::vector<FrameSpan> trans_intervals;
  std::vector<FrameSpan> all_intervals;  // extended + trans_intervals: the batch of crops
  std::vector<std::string> texts;        // per crop; "" for transitions
  std::vector<int> lengths;              // per crop
  int n_uncond = 0;

  // Long texts (PlanOptions::max_text_frames): a text interval longer than max_text_frames is
  // cut into consecutive pieces of the same text, each at most max_text_frames long, and
  // `original` lists the pieces. text_source[k] is the index (in the input, file order) of the
  // interval that text k of `original` is a piece of. Both empty / 0 when nothing was cut, so
  // a plan without long texts is exactly the reference's.
  int max_text_frames = 0;
  std::vector<int> text_source;

  bool tie = false;
  std::vector<TieSite> tie_sites;
  // Every outcome of the tie sites (cartesian product of their candidates, capped; see
  // PlanOptions::max_alternatives). Alternative plans have no id/source/tie fields of their own.
  std::vector<PlanAlternative> alternatives;
};

struct PlanAlternative {
  std::vector<int> bases;  // the chosen text index per tie site
  Plan plan;
};

}  // namespace stmc
