#include "evaluator/evaluator_training.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <deque>
#include <random>

#include "core/file_util.h"
#include "data/clip_index.h"
#include "evaluator/evaluator_file.h"
#include "io/safetensors.h"
#include "motion/smplrifke.h"
#include "stmc/error.h"
#include "text/tokenizer.h"
#include "train/adamw.h"

namespace stmc::evaluator {
namespace {

using motion::smplrifke::kNumFeats;
constexpr double kNormalizerEps = 1e-12;
constexpr int kMinFrames = 20;  // 1 s
constexpr int kMinWindow = 40;  // 2 s

// A training example: a window of a clip and one of its captions.
struct Sample {
  int clip = 0;
  int start = 0, length = 0;
  int caption = 0;
};

// The dataset folder: clips, feature rows and statistics, and the GloVe vectors of its words.
struct TrainingData {
  data::ClipIndex index;
  data::FeatureStore store;
  text::WordVectors glove;
};

TrainingData load_training_data(const EvaluatorConfig& cfg, const std::string& dir) {
  data::ClipIndex index = data::ClipIndex::load(dir);
  data::FeatureStore store = data::FeatureStore::load(dir);
  data::check_clip_rows(index, store, dir);
  text::WordVectors glove =
      text::WordVectors::from(io::SafeTensors::load(dir + "/vocab.safetensors"), "text");
  if (glove.dim() != cfg.word_dim)
    throw_invalid(dir + "/vocab.safetensors: vectors of " + std::to_string(glove.dim()) +
                  " values, the evaluator config expects " + std::to_string(cfg.word_dim));
  return {std::move(index), std::move(store), std::move(glove)};
}

// The clips trained on: split "train", not time-reversed, at least kMinFrames, captioned.
std::vector<int> training_clips(const data::ClipIndex& index) {
  std::vector<int> train;
  for (size_t i = 0; i < index.clips.size(); ++i) {
    const auto& c = index.clips[i];
    if (c.split == "train" && !c.reversed && c.n_frames >= kMinFrames && !c.captions.empty())
      train.push_back(static_cast<int>(i));
  }
  return train;
}

// The words the model file's vocabulary keeps: every caption word of the data (all splits: the
// words only) and of `vocab_texts` when given.
std::vector<std::string> vocabulary_words(const data::ClipIndex& index,
                                          const std::string& vocab_texts) {
  std::vector<std::string> words;
  for (const auto& c : index.clips)
    for (const auto& cap : c.captions)
      for (auto& w : text::tokenize(cap.text)) words.push_back(std::move(w));
  if (!vocab_texts.empty())
    for (auto& w : text::tokenize(core::read_file(vocab_texts))) words.push_back(std::move(w));
  return words;
}

// The next batch of distinct clips from the shuffled `order` (reshuffled when used up, at
// `pos`): a random window of each (2 s to max_frames; multi-action and short clips whole, up to
// max_frames) and a random caption.
class BatchDrawer {
 public:
  BatchDrawer(const data::ClipIndex& index, std::vector<int> clips, int max_frames, uint64_t seed)
      : index_(index),
        order_(std::move(clips)),
        pos_(order_.size()),
        max_frames_(max_frames),
        rng_(seed) {}

  std::vector<Sample> draw(int batch) {
    std::vector<Sample> out;
    while (static_cast<int>(out.size()) < batch) {
      if (pos_ >= order_.size()) {
        std::shuffle(order_.begin(), order_.end(), rng_);
        pos_ = 0;
      }
      const auto& c = index_.clips[order_[pos_]];
      Sample s;
      s.clip = order_[pos_++];
      const int hi = std::min(c.n_frames, max_frames_);
      if (c.multi_action || c.n_frames <= kMinWindow) {
        s.length = hi;
      } else {
        s.length = std::uniform_int_distribution<int>(kMinWindow, hi)(rng_);
      }
      s.start = std::uniform_int_distribution<int>(0, c.n_frames - s.length)(rng_);
      s.caption =
          std::uniform_int_distribution<int>(0, static_cast<int>(c.captions.size()) - 1)(rng_);
      out.push_back(s);
    }
    return out;
  }

 private:
  const data::ClipIndex& index_;
  std::vector<int> order_;
  size_t pos_;
  int max_frames_;
  std::mt19937_64 rng_;
};

// A batch as the network takes it.
struct BatchTensors {
  torch::Tensor x;      // [B, L, kNumFeats] normalized features, zero on padding
  torch::Tensor mask;   // [B, L] valid frames
  torch::Tensor w;      // [B, K, word_dim] the captions' word vectors
  torch::Tensor wmask;  // [B, K] valid words
  torch::Tensor neg;    // [B, B] true: not a negative (same action label or same caption)
};

BatchTensors batch_tensors(const std::vector<Sample>& batch, const TrainingData& data,
                           const text::WordVectors& vocab, const EvaluatorConfig& cfg) {
  const int64_t B = static_cast<int64_t>(batch.size());
  const int K = cfg.max_words;
  int64_t L = 0;
  for (const auto& s : batch) L = std::max<int64_t>(L, s.length);
  BatchTensors t{torch::zeros({B, L, kNumFeats}), torch::zeros({B, L}, torch::kBool),
                 torch::zeros({B, K, cfg.word_dim}), torch::zeros({B, K}, torch::kBool),
                 torch::zeros({B, B}, torch::kBool)};
  const data::FeatureStore& store = data.store;
  auto xa = t.x.accessor<float, 3>();
  auto ma = t.mask.accessor<bool, 2>();
  for (int64_t b = 0; b < B; ++b) {
    const auto& s = batch[b];
    const auto& c = data.index.clips[s.clip];
    for (int f = 0; f < s.length; ++f) {
      const float* row = store.row(c.offset + s.start + f);
      ma[b][f] = true;
      for (int d = 0; d < kNumFeats; ++d)
        xa[b][f][d] =
            static_cast<float>((row[d] - store.mean[d]) / (store.std[d] + kNormalizerEps));
    }
    const text::EncodedText enc = text::encode_text(vocab, c.captions[s.caption].text, K);
    std::vector<uint8_t> m;
    const std::vector<float> v = text::token_vectors(vocab, enc, K, &m);
    if (enc.ids.empty()) m[0] = 1;
    std::memcpy(t.w[b].data_ptr<float>(), v.data(), v.size() * sizeof(float));
    for (int k = 0; k < K; ++k) t.wmask[b][k] = m[k] != 0;
  }
  auto na = t.neg.accessor<bool, 2>();
  for (int64_t i = 0; i < B; ++i)
    for (int64_t j = 0; j < B; ++j) {
      if (i == j) continue;
      const auto& ci = data.index.clips[batch[i].clip];
      const auto& cj = data.index.clips[batch[j].clip];
      na[i][j] = (!ci.action_key.empty() && ci.action_key == cj.action_key) ||
                 ci.captions[batch[i].caption].text == cj.captions[batch[j].caption].text;
    }
  return t;
}

// Symmetric InfoNCE: each motion against every caption of the batch and back, with the
// non-negatives masked out.
torch::Tensor contrastive_loss(EvaluatorNet& net, const BatchTensors& t, double temperature) {
  const torch::Tensor zm = net->encode_motion(t.x, t.mask);  // [B, E]
  const torch::Tensor zt = net->encode_text(t.w, t.wmask);   // [B, E]
  torch::Tensor logits = zm.matmul(zt.t()) / temperature;    // [B, B]
  logits = logits.masked_fill(t.neg, -1e9);
  const torch::Tensor target = torch::arange(t.x.size(0), torch::kLong);
  return 0.5 * (torch::nn::functional::cross_entropy(logits, target) +
                torch::nn::functional::cross_entropy(logits.t(), target));
}

}  // namespace

EvaluatorTrainResult train_evaluator(const EvaluatorConfig& cfg, const EvaluatorTrainOptions& o) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  std::ostream* log = o.log;
  const TrainingData data = load_training_data(cfg, o.data_dir);
  const std::vector<int> train = training_clips(data.index);
  EvaluatorFile file;
  file.config = cfg;
  file.vocab = data.glove.subset(vocabulary_words(data.index, o.vocab_texts));
  file.mean = data.store.mean;
  file.std = data.store.std;
  if (static_cast<int>(train.size()) < o.batch)
    throw_invalid(o.data_dir + ": only " + std::to_string(train.size()) +
                  " training clips, fewer than the batch size");
  if (log)
    *log << "eval train: " << train.size() << " training clips, vocabulary " << file.vocab.size()
         << " words" << std::endl;

  torch::manual_seed(o.seed);
  file.net = EvaluatorNet(cfg);
  file.net->train();
  std::vector<torch::Tensor> params;
  int64_t n_params = 0;
  for (auto& p : file.net->parameters()) {
    params.push_back(p);
    n_params += p.numel();
  }
  if (log) *log << "eval train: " << n_params << " parameters" << std::endl;
  train::AdamW opt(params, {});
  BatchDrawer drawer(data.index, train, cfg.max_frames, o.seed);

  EvaluatorTrainResult res;
  std::deque<double> recent;  // the last 100 losses
  auto last_ckpt = Clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  auto checkpoint = [&] {
    file.net->eval();
    save_evaluator(o.out, file);
    file.net->train();
    last_ckpt = Clock::now();
  };
  while ((o.max_steps <= 0 || res.steps < o.max_steps) && elapsed() < o.minutes * 60.0) {
    const BatchTensors batch = batch_tensors(drawer.draw(o.batch), data, file.vocab, cfg);
    const torch::Tensor loss = contrastive_loss(file.net, batch, cfg.temperature);
    for (auto& p : params) p.mutable_grad() = torch::Tensor();
    loss.backward();
    const double lr = o.lr * std::min(1.0, static_cast<double>(res.steps + 1) / o.warmup);
    opt.step(lr);
    ++res.steps;
    recent.push_back(loss.item<double>());
    if (recent.size() > 100) recent.pop_front();
    if (log && res.steps % 50 == 0) {
      double m = 0;
      for (double v : recent) m += v;
      *log << "step " << res.steps << "  loss " << m / recent.size() << "  "
           << static_cast<int>(elapsed()) << " s" << std::endl;
    }
    if (std::chrono::duration<double>(Clock::now() - last_ckpt).count() >= o.checkpoint_s)
      checkpoint();
  }
  checkpoint();
  res.seconds = elapsed();
  for (double v : recent) res.loss += v;
  if (!recent.empty()) res.loss /= recent.size();
  return res;
}

}  // namespace stmc::evaluator
