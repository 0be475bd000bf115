#include "evaluator/evaluator_training.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <deque>
#include <random>
#include <set>

#include "core/file_util.h"
#include "data/clip_index.h"
#include "evaluator/evaluator_file.h"
#include "io/safetensors.h"
#include "stmc/error.h"
#include "text/tokenizer.h"
#include "train/adamw.h"

namespace stmc::evaluator {
namespace {

constexpr double kNormalizerEps = 1e-12;
constexpr int kMinFrames = 20;  // 1 s
constexpr int kMinWindow = 40;  // 2 s

struct Sample {
  int clip = 0;
  int start = 0, length = 0;
  int caption = 0;
};

}  // namespace

EvaluatorTrainResult train_evaluator(const EvaluatorConfig& cfg, const EvaluatorTrainOptions& o) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  std::ostream* log = o.log;
  const data::ClipIndex index = data::ClipIndex::load(o.data_dir);
  const data::FeatureStore store = data::FeatureStore::load(o.data_dir);
  data::check_clip_rows(index, store, o.data_dir);
  const text::WordVectors glove =
      text::WordVectors::from(io::SafeTensors::load(o.data_dir + "/vocab.safetensors"), "text");
  if (glove.dim() != cfg.word_dim)
    throw_invalid(o.data_dir + "/vocab.safetensors: vectors of " + std::to_string(glove.dim()) +
                  " values, the evaluator config expects " + std::to_string(cfg.word_dim));

  // The vocabulary the model file keeps: every caption word of the data (all splits: words only)
  // and of --vocab-texts.
  std::vector<std::string> words;
  std::vector<int> train;
  for (size_t i = 0; i < index.clips.size(); ++i) {
    const auto& c = index.clips[i];
    for (const auto& cap : c.captions)
      for (auto& w : text::tokenize(cap.text)) words.push_back(std::move(w));
    if (c.split == "train" && !c.reversed && c.n_frames >= kMinFrames && !c.captions.empty())
      train.push_back(static_cast<int>(i));
  }
  if (!o.vocab_texts.empty())
    for (auto& w : text::tokenize(core::read_file(o.vocab_texts))) words.push_back(std::move(w));
  EvaluatorFile file;
  file.config = cfg;
  file.vocab = glove.subset(words);
  file.mean = store.mean;
  file.std = store.std;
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
  std::mt19937_64 rng(o.seed);
  std::vector<int> order = train;
  size_t pos = order.size();

  EvaluatorTrainResult res;
  std::deque<double> recent;
  auto last_ckpt = Clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  auto checkpoint = [&] {
    file.net->eval();
    save_evaluator(o.out, file);
    file.net->train();
    last_ckpt = Clock::now();
  };
  const int K = cfg.max_words;
  while ((o.max_steps <= 0 || res.steps < o.max_steps) && elapsed() < o.minutes * 60.0) {
    // Batch of distinct clips.
    std::vector<Sample> batch;
    while (static_cast<int>(batch.size()) < o.batch) {
      if (pos >= order.size()) {
        std::shuffle(order.begin(), order.end(), rng);
        pos = 0;
      }
      const auto& c = index.clips[order[pos]];
      Sample s;
      s.clip = order[pos++];
      const int hi = std::min(c.n_frames, cfg.max_frames);
      if (c.multi_action || c.n_frames <= kMinWindow) {
        s.length = hi;
      } else {
        s.length = std::uniform_int_distribution<int>(kMinWindow, hi)(rng);
      }
      s.start = std::uniform_int_distribution<int>(0, c.n_frames - s.length)(rng);
      s.caption =
          std::uniform_int_distribution<int>(0, static_cast<int>(c.captions.size()) - 1)(rng);
      batch.push_back(s);
    }
    const int64_t B = o.batch;
    int64_t L = 0;
    for (const auto& s : batch) L = std::max<int64_t>(L, s.length);
    auto x = torch::zeros({B, L, 205});
    auto mask = torch::zeros({B, L}, torch::kBool);
    auto w = torch::zeros({B, K, cfg.word_dim});
    auto wmask = torch::zeros({B, K}, torch::kBool);
    auto neg = torch::zeros({B, B}, torch::kBool);  // true: not a negative
    {
      auto xa = x.accessor<float, 3>();
      auto ma = mask.accessor<bool, 2>();
      for (int64_t b = 0; b < B; ++b) {
        const auto& s = batch[b];
        const auto& c = index.clips[s.clip];
        for (int t = 0; t < s.length; ++t) {
          const float* f = store.row(c.offset + s.start + t);
          ma[b][t] = true;
          for (int d = 0; d < 205; ++d)
            xa[b][t][d] =
                static_cast<float>((f[d] - store.mean[d]) / (store.std[d] + kNormalizerEps));
        }
        const text::EncodedText enc = text::encode_text(file.vocab, c.captions[s.caption].text, K);
        std::vector<uint8_t> m;
        const std::vector<float> v = text::token_vectors(file.vocab, enc, K, &m);
        if (enc.ids.empty()) m[0] = 1;
        std::memcpy(w[b].data_ptr<float>(), v.data(), v.size() * sizeof(float));
        for (int t = 0; t < K; ++t) wmask[b][t] = m[t] != 0;
      }
      auto na = neg.accessor<bool, 2>();
      for (int64_t i = 0; i < B; ++i)
        for (int64_t j = 0; j < B; ++j) {
          if (i == j) continue;
          const auto& ci = index.clips[batch[i].clip];
          const auto& cj = index.clips[batch[j].clip];
          na[i][j] = (!ci.action_key.empty() && ci.action_key == cj.action_key) ||
                     ci.captions[batch[i].caption].text == cj.captions[batch[j].caption].text;
        }
    }
    const torch::Tensor zm = file.net->encode_motion(x, mask);   // [B, E]
    const torch::Tensor zt = file.net->encode_text(w, wmask);    // [B, E]
    torch::Tensor logits = zm.matmul(zt.t()) / cfg.temperature;  // [B, B]
    logits = logits.masked_fill(neg, -1e9);
    const torch::Tensor target = torch::arange(B, torch::kLong);
    const torch::Tensor loss = 0.5 * (torch::nn::functional::cross_entropy(logits, target) +
                                      torch::nn::functional::cross_entropy(logits.t(), target));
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
