// MTT-style benchmarks (spec §9): which atomic texts our data covers and which test clips are
// their ground truth, the paper's timeline recipe, and the benchmark manifest (a JSON file in
// bench/ that names the timelines file, the atomic texts and their ground truth).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "data/clip_index.h"
#include "stmc/body_parts.h"
#include "stmc/timeline.h"

namespace stmc::eval {

struct AtomicText {
  std::string text;
  BodyPartSet parts = 0;
};
// `text # bp # bp ...` per line (texts.txt of MTT); errors name the file and line.
std::vector<AtomicText> read_atomic_texts(const std::string& path);

// A ground-truth motion: frames [start, end) of a dataset clip.
struct GroundTruthClip {
  std::string clip;
  int start = 0, end = 0;
};

struct TextCoverage {
  AtomicText text;
  // The label the data gives this text: the most common action key (data::ClipIndex) among the
  // clips that have it verbatim as a caption (the caption templates write the atomic texts'
  // phrasing); empty when no clip has it.
  std::string action_key;
  int caption_clips = 0;                      // clips (any split) captioned with it
  std::vector<GroundTruthClip> ground_truth;  // the test clips with that action key
  bool covered() const { return !ground_truth.empty(); }
  // "" when covered, else why not ("no caption in the data", "no test clip of <key>").
  std::string reason() const;
};

// Ground-truth windows are a clip's middle `max_gt_frames` frames (clips are mostly 1–6 s).
std::vector<TextCoverage> text_coverage(const data::ClipIndex& index,
                                        const std::vector<AtomicText>& texts,
                                        int max_gt_frames = 200);

// The MTT recipe (spec §9): A then B on track 0 with durations ~ N(mean, std) s rounded to 2
// decimals and capped at `max_s` (and floored at `min_s`, so no prompt is a blip); C on track 1
// under A (left), B (right), the longer of the two (bonus) or across both, drawn with weights
// [2, 2, 2, 1], with body parts inside the complement of those under it; the text weights are the
// sum of the parts' weights (legs 3, others 1). A draw with no text that fits is redrawn.
struct MttRecipe {
  int count = 500;
  uint64_t seed = 1234;
  double mean_s = 6.0, std_s = 1.2, max_s = 9.2, min_s = 2.0;
};
std::vector<Timeline> sample_mtt_timelines(const std::vector<AtomicText>& texts,
                                           const MttRecipe& recipe);

struct Benchmark {
  std::string name;
  std::string manifest_path;            // where it was read from ("" if built in memory)
  std::string timelines;                // as written in the manifest (relative, or "golden:REL")
  std::string timelines_path;           // resolved
  std::vector<TextCoverage> texts;      // the covered atomic texts (with ground truth)
  std::vector<TextCoverage> uncovered;  // the others, reported separately
  std::string dataset;                  // what the ground truth refers to (for messages)
  std::string recipe_json;              // the recipe and seed, as JSON ("" for given files)

  // -1 when `text` is not a covered atomic text.
  int text_index(const std::string& text) const;
  // Reads a manifest; "timelines" is relative to the manifest's folder, or "golden:REL" for a
  // file of the golden folder ($STMC_GOLDEN_DIR, else ../shared/golden beside the checkout the
  // manifest is in), so the paper's MTT.txt is read where it is, never copied.
  static Benchmark load(const std::string& manifest_path);
  std::string to_json() const;
  void save(const std::string& manifest_path) const;
  std::vector<Timeline> read_timelines() const;
};

// The clip of ground-truth window `g` in `index` (read from index.dir). Throws kInvalid, naming
// `where` (the benchmark), when the clip is not in the index or [start, end) is not inside it.
const data::IndexedClip& ground_truth_clip(const data::ClipIndex& index, const GroundTruthClip& g,
                                           const std::string& where);

// The golden folder for "golden:" paths, given the manifest's folder.
std::string golden_dir_for(const std::string& manifest_dir);

}  // namespace stmc::eval
