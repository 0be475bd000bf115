// What the trainer reads (docs/training.md): clips of normalized 205-d features with captions as
// GloVe word ids, the train/val split, and the statistics that go into the model file. Bound to
// the folder `stmc data build` writes (src/data/dataset_builder.h: features.safetensors,
// stats.safetensors, index.json, vocab.safetensors); tests fill one in memory. Torch-free.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "motion/smplrifke.h"
#include "stmc/body_parts.h"
#include "text/word_vectors.h"

namespace stmc::train {

inline constexpr int kNumFeatures = motion::smplrifke::kNumFeats;  // spec §6

struct TrainCaption {
  std::string text;
  std::vector<int> ids;  // word ids into TrainingSet::vocab, text::kUnknownToken for OOV words
  BodyPartSet parts = kAllBodyParts;  // the body parts the caption is about (index.json "parts")
};

struct TrainClip {
  std::string id;
  int64_t offset = 0;  // first row in TrainingSet::features
  int n_frames = 0;
  bool multi_action = false;  // several captioned actions in sequence: crop it whole
  // The clip's sampling weight against captured clips (index.json "weight": the build's
  // --stylized-weight for artist clips, else 1): scales its visits per epoch (epoch_slots).
  double weight = 1.0;
  std::string action_key;  // index.json's actions joined with '+' ("" when unlabelled)
  std::vector<TrainCaption> captions;
};

struct TrainingSet {
  std::vector<float> features;        // [N_frames, 205], normalized with mean/std below
  std::vector<double> mean, std;      // [205] motion normalizer (train frames)
  std::vector<TrainClip> train, val;  // test clips are never loaded
  text::WordVectors vocab;            // GloVe subset (ids above index it)
  std::string label;                  // where it came from, for messages

  const float* frame(int64_t row) const { return features.data() + row * kNumFeatures; }
  int64_t n_frames() const { return static_cast<int64_t>(features.size() / kNumFeatures); }

  // Reads a `stmc data build` folder: normalizes the features with stats.safetensors
  // ((x − mean)/(std + 1e-12), reference Normalizer), tokenizes every caption with the
  // vocabulary (at most `max_tokens` words; longer captions are cut). Clips shorter than
  // `min_frames` are skipped. Errors name the file and the field. A non-empty `stats_path` (a
  // stats.safetensors, e.g. of the dataset a base model was trained on, for fine-tuning)
  // normalizes with its "mean"/"std" instead of the folder's own.
  static TrainingSet load_dir(const std::string& dir, int max_tokens, int min_frames = 1,
                              const std::string& stats_path = "");

  // Normalizes raw features in place with mean/std (used by load_dir and by tests).
  void normalize_features();
  // Tokenizes `text` with the vocabulary (at most max_tokens words).
  TrainCaption make_caption(const std::string& text, int max_tokens) const;
  // A fingerprint of the data (clip counts, frames) that a checkpoint records, so a resume on
  // another dataset is refused.
  std::string fingerprint() const;
};

}  // namespace stmc::train
