#include "evaluator/evaluator.h"

#include <algorithm>
#include <cstring>
#include <numeric>

#include "evaluator/evaluator_file.h"
#include "motion/smplrifke.h"
#include "stmc/error.h"
#include "stmc/shipped_models.h"
#include "text/tokenizer.h"

namespace stmc::evaluator {

using motion::smplrifke::kNumFeats;
namespace {
constexpr double kNormalizerEps = 1e-12;  // as the generator's Normalizer (spec §4)
constexpr int kBatch = 64;
}  // namespace

struct Evaluator::Impl {
  EvaluatorFile file;
};

Evaluator::Evaluator(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Evaluator::Evaluator(Evaluator&&) noexcept = default;
Evaluator& Evaluator::operator=(Evaluator&&) noexcept = default;
Evaluator::~Evaluator() = default;

Evaluator Evaluator::load(const std::string& path) {
  auto impl = std::make_unique<Impl>();
  impl->file = load_evaluator(path);
  return Evaluator(std::move(impl));
}

int Evaluator::dim() const {
  return impl_->file.config.embed;
}

eval::Embeddings Evaluator::embed_motions(const std::vector<std::vector<float>>& windows) const {
  EvaluatorFile& f = impl_->file;
  eval::Embeddings out;
  out.dim = f.config.embed;
  out.rows.assign(windows.size() * out.dim, 0.0);
  // Sorted by length so that a batch pads little.
  std::vector<size_t> order(windows.size());
  std::iota(order.begin(), order.end(), 0);
  for (size_t i = 0; i < windows.size(); ++i)
    if (windows[i].empty() || windows[i].size() % kNumFeats != 0)
      throw_invalid("evaluator: motion window " + std::to_string(i) + " is not [T >= 1, " +
                    std::to_string(kNumFeats) + "] features");
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return windows[a].size() < windows[b].size(); });
  torch::NoGradGuard no_grad;
  for (size_t b0 = 0; b0 < order.size(); b0 += kBatch) {
    const size_t n = std::min<size_t>(kBatch, order.size() - b0);
    int64_t L = 0;
    for (size_t k = 0; k < n; ++k)
      L = std::max<int64_t>(L, static_cast<int64_t>(windows[order[b0 + k]].size() / kNumFeats));
    auto x = torch::zeros({static_cast<int64_t>(n), L, kNumFeats});
    auto mask = torch::zeros({static_cast<int64_t>(n), L}, torch::kBool);
    auto xa = x.accessor<float, 3>();
    auto ma = mask.accessor<bool, 2>();
    for (size_t k = 0; k < n; ++k) {
      const std::vector<float>& w = windows[order[b0 + k]];
      const int64_t T = static_cast<int64_t>(w.size() / kNumFeats);
      for (int64_t t = 0; t < T; ++t) {
        ma[k][t] = true;
        for (int d = 0; d < kNumFeats; ++d)
          xa[k][t][d] =
              static_cast<float>((w[t * kNumFeats + d] - f.mean[d]) / (f.std[d] + kNormalizerEps));
      }
    }
    const torch::Tensor e = f.net->encode_motion(x, mask).to(torch::kFloat64).contiguous();
    const double* p = e.data_ptr<double>();
    for (size_t k = 0; k < n; ++k)
      std::copy(p + k * out.dim, p + (k + 1) * out.dim, out.rows.begin() + order[b0 + k] * out.dim);
  }
  return out;
}

eval::Embeddings Evaluator::embed_texts(const std::vector<std::string>& texts) const {
  EvaluatorFile& f = impl_->file;
  const int K = f.config.max_words;
  eval::Embeddings out;
  out.dim = f.config.embed;
  torch::NoGradGuard no_grad;
  for (size_t b0 = 0; b0 < texts.size(); b0 += kBatch) {
    const size_t n = std::min<size_t>(kBatch, texts.size() - b0);
    auto w = torch::zeros({static_cast<int64_t>(n), K, f.config.word_dim});
    auto mask = torch::zeros({static_cast<int64_t>(n), K}, torch::kBool);
    for (size_t k = 0; k < n; ++k) {
      const text::EncodedText enc = text::encode_text(f.vocab, texts[b0 + k], K);
      std::vector<uint8_t> m;
      const std::vector<float> v = text::token_vectors(f.vocab, enc, K, &m);
      if (enc.ids.empty()) m[0] = 1;  // no word at all: one unknown token, never an empty text
      std::memcpy(w[k].data_ptr<float>(), v.data(), v.size() * sizeof(float));
      for (int t = 0; t < K; ++t) mask[k][t] = m[t] != 0;
    }
    const torch::Tensor e = f.net->encode_text(w, mask).to(torch::kFloat64).contiguous();
    out.rows.insert(out.rows.end(), e.data_ptr<double>(), e.data_ptr<double>() + e.numel());
  }
  return out;
}

std::vector<std::string> Evaluator::unknown_words(const std::string& text) const {
  return text::encode_text(impl_->file.vocab, text, impl_->file.config.max_words).unknown;
}

std::string default_evaluator_model() {
  return find_shipped_model(kShippedEvaluator, "STMC_EVALUATOR",
                            "train one with `stmc eval train --data DIR --out FILE`");
}

}  // namespace stmc::evaluator
