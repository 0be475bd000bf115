#include "train/training_set.h"

#include "data/clip_index.h"
#include "io/safetensors.h"
#include "stmc/error.h"
#include "text/tokenizer.h"

namespace stmc::train {

namespace {
constexpr double kNormalizerEps = 1e-12;  // reference Normalizer eps (spec §4)
}  // namespace

TrainCaption TrainingSet::make_caption(const std::string& text, int max_tokens) const {
  TrainCaption c;
  c.text = text;
  c.ids = text::encode_text(vocab, text, max_tokens).ids;
  return c;
}

void TrainingSet::normalize_features() {
  const int64_t n = n_frames();
  for (int64_t r = 0; r < n; ++r) {
    float* f = features.data() + r * kNumFeatures;
    for (int k = 0; k < kNumFeatures; ++k)
      f[k] = static_cast<float>((f[k] - mean[k]) / (std[k] + kNormalizerEps));
  }
}

std::string TrainingSet::fingerprint() const {
  int64_t train_frames = 0, val_frames = 0;
  for (const auto& c : train) train_frames += c.n_frames;
  for (const auto& c : val) val_frames += c.n_frames;
  return "train " + std::to_string(train.size()) + " clips / " + std::to_string(train_frames) +
         " frames, val " + std::to_string(val.size()) + " clips / " + std::to_string(val_frames) +
         " frames, vocab " + std::to_string(vocab.size()) + " words";
}

TrainingSet TrainingSet::load_dir(const std::string& dir, int max_tokens, int min_frames,
                                  const std::string& stats_path) {
  TrainingSet ts;
  ts.label = dir;
  // One reader of a dataset folder's index.json, features and statistics (src/data/clip_index.h).
  data::FeatureStore store = data::FeatureStore::load(dir, stats_path);
  ts.mean = std::move(store.mean);
  ts.std = std::move(store.std);
  ts.features = std::move(store.features);
  if (!stats_path.empty()) ts.label += " (normalized with " + stats_path + ")";
  {
    const io::SafeTensors vs = io::SafeTensors::load(dir + "/vocab.safetensors");
    ts.vocab = text::WordVectors::from(vs, "text");
  }
  ts.normalize_features();

  const std::string index_path = dir + "/index.json";
  const data::ClipIndex index = data::ClipIndex::load(dir);
  const int64_t n_rows = ts.n_frames();
  for (const data::IndexedClip& ic : index.clips) {
    if (ic.split != "train" && ic.split != "val") continue;
    data::check_clip_rows(ic, n_rows, dir);
    if (ic.n_frames < min_frames) continue;
    TrainClip c;
    c.id = ic.id;
    c.offset = ic.offset;
    c.n_frames = ic.n_frames;
    c.multi_action = ic.multi_action;
    c.action_key = ic.action_key;
    c.weight = ic.weight;
    for (const data::ClipCaption& cap : ic.captions) {
      c.captions.push_back(ts.make_caption(cap.text, max_tokens));
      c.captions.back().parts = cap.parts == 0 ? kAllBodyParts : cap.parts;  // none = all parts
    }
    if (c.captions.empty()) continue;
    (ic.split == "train" ? ts.train : ts.val).push_back(std::move(c));
  }
  if (ts.train.empty()) throw_format(index_path + ": no training clips");
  if (ts.val.empty()) throw_format(index_path + ": no validation clips");
  return ts;
}

}  // namespace stmc::train
