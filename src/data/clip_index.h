// The clip index of a `stmc data build` folder (docs/data.md, "Dataset format") as evaluation
// needs it: every split (the trainer's TrainingSet drops the test clips), each clip's action
// label with the side as the motion has it, and the raw (unnormalized) features on request.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "motion/smplrifke.h"
#include "stmc/body_parts.h"

namespace stmc::data {

using motion::smplrifke::kNumFeats;  // features per frame

struct ClipCaption {
  std::string text;
  BodyPartSet parts = 0;
};

struct IndexedClip {
  std::string id;
  std::string split;  // "train", "val" or "test"
  bool mirrored = false;
  bool reversed = false;  // a time-reversed copy (docs/data.md): training data, not ground truth
  bool multi_action = false;
  // Keyframed by an artist (Quaternius, KayKit; docs/data.md), and the sampling weight the
  // build gave it relative to captured clips (`data build --stylized-weight`); 1 for others.
  bool stylized = false;
  double weight = 1.0;
  int64_t offset = 0;  // first row in features.safetensors
  int n_frames = 0;
  // The clip's actions joined with '+', with left/right swapped for mirrored clips (the builder
  // records the source's labels; the mirror's captions and motion have the other side), e.g.
  // "wave (left)", "walk+stop"; empty when the data has no parsed action.
  std::string action_key;
  std::vector<ClipCaption> captions;
};

struct ClipIndex {
  std::string dir;
  std::vector<IndexedClip> clips;
  int64_t n_rows = 0;  // rows of features.safetensors (from index.json "n_frames")

  // Reads DIR/index.json. Errors name the file and the field.
  static ClipIndex load(const std::string& dir);
  // Index of the clip with this id, or -1.
  int find(const std::string& id) const;
};

// Throws kFormat, naming DIR/index.json, the clip and DIR/features.safetensors, unless the
// clip's rows [offset, offset + n_frames) are among the n_rows rows read from that file.
// (ClipIndex::load checks them against index.json's own row count only.)
void check_clip_rows(const IndexedClip& c, int64_t n_rows, const std::string& dir);

// The dataset's feature rows and normalizer: features.safetensors read whole (F32 [N, 205],
// unnormalized) and stats.safetensors (mean, std [205]), or the statistics of `stats_path`
// instead when it is given (another dataset's, for fine-tuning).
struct FeatureStore {
  std::vector<float> features;
  std::vector<double> mean, std;
  static FeatureStore load(const std::string& dir, const std::string& stats_path = "");
  const float* row(int64_t r) const { return features.data() + r * kNumFeats; }
  int64_t n_rows() const { return static_cast<int64_t>(features.size() / kNumFeats); }
};

// check_clip_rows for every clip of `index` against the rows of `store` (both read from DIR):
// what a reader of clip rows calls before its first store.row(clip.offset + ...).
void check_clip_rows(const ClipIndex& index, const FeatureStore& store, const std::string& dir);

// Swaps the words "left" and "right" (the mirror of a label).
std::string swap_left_right(const std::string& s);

}  // namespace stmc::data
