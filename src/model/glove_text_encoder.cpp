#include "model/glove_text_encoder.h"

#include <algorithm>
#include <cstring>

#include "model/clip_text_encoder.h"
#include "stmc/error.h"
#include "text/tokenizer.h"

namespace stmc::model {

GloveTextEncoder::GloveTextEncoder(text::WordVectors vocab, int n_tokens)
    : vocab_(std::move(vocab)), n_tokens_(n_tokens) {
  if (n_tokens_ < 1) throw_invalid("GloVe text encoder: n_tokens must be >= 1");
  if (vocab_.size() == 0) throw_invalid("GloVe text encoder: the vocabulary is empty");
}

TextTokens GloveTextEncoder::encode(const std::vector<std::string>& texts) const {
  const int64_t n = static_cast<int64_t>(texts.size()), k = n_tokens_, d = vocab_.dim();
  TextTokens out{torch::zeros({n, k, d}, torch::kFloat32), torch::zeros({n, k}, torch::kBool)};
  float* dst = out.tokens.data_ptr<float>();
  bool* m = out.mask.data_ptr<bool>();
  for (int64_t i = 0; i < n; ++i) {
    const text::EncodedText enc =
        text::encode_text(vocab_, texts[static_cast<size_t>(i)], n_tokens_);
    for (size_t j = 0; j < enc.ids.size() && static_cast<int64_t>(j) < k; ++j) {
      m[i * k + static_cast<int64_t>(j)] = true;
      if (enc.ids[j] == text::kUnknownToken) continue;  // zero vector, as at training
      std::memcpy(dst + (i * k + static_cast<int64_t>(j)) * d, vocab_.vector(enc.ids[j]),
                  static_cast<size_t>(d) * sizeof(float));
    }
  }
  return out;
}

TextReport GloveTextEncoder::report(const std::string& text) const {
  const text::EncodedText all = text::encode_text(vocab_, text, 1 << 20);
  TextReport r;
  r.unknown = all.unknown;
  r.dropped_words = std::max(0, static_cast<int>(all.ids.size()) - n_tokens_);
  return r;
}

std::unique_ptr<TextEncoder> embedded_text_encoder(const ModelFile& file,
                                                   const std::string& label) {
  if (file.text_encoder.kind == kGloveWordsKind) {
    // Our own models (stmc train): the vocabulary travels inside the model file.
    const std::string prefix(kTextVocabPrefix);
    auto vocab = text::WordVectors::from(file.tensors, prefix.substr(0, prefix.size() - 1));
    return std::make_unique<GloveTextEncoder>(std::move(vocab), file.text_encoder.n_tokens);
  }
  if (file.text_encoder.kind == kClipKind) return clip_text_encoder_from(file, label);
  if (file.text_table) return std::make_unique<TableTextEncoder>(*file.text_table);
  throw_invalid(label + ": the model has no embedded text table; give one with a text-table file");
}

}  // namespace stmc::model
