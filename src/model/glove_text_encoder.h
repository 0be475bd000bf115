// The text encoder of our own models (text_encoder.kind "glove-words", docs/training.md): one
// token per word, its GloVe vector from the vocabulary embedded in the model file
// (text_vocab.*), tokenised and OOV-handled exactly as at training (src/text/tokenizer.h).
// Every text is padded to n_tokens tokens (masked) so that the motion frames sit at the PE
// positions they had in training; "" (the unconditional input) is zero tokens, all masked.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "model/model_file.h"
#include "model/text_encoder.h"
#include "text/word_vectors.h"

namespace stmc::model {

// What the encoder made of one text, for warnings shown to the user.
struct TextReport {
  std::vector<std::string> unknown;  // words not in the vocabulary (zero vector)
  int dropped_words = 0;             // words beyond n_tokens (cut)
};

class GloveTextEncoder : public TextEncoder {
 public:
  GloveTextEncoder(text::WordVectors vocab, int n_tokens);

  // [N, n_tokens, dim]; never throws for a text (unknown words are zero vectors).
  TextTokens encode(const std::vector<std::string>& texts) const override;
  int64_t dim() const override { return vocab_.dim(); }
  int64_t max_tokens() const override { return n_tokens_; }

  TextReport report(const std::string& text) const;
  const text::WordVectors& vocabulary() const { return vocab_; }

 private:
  text::WordVectors vocab_;
  int n_tokens_;
};

// The text encoder a model file carries: its GloVe vocabulary (kind "glove-words"), its CLIP
// text tower (kind "clip", clip_text_encoder.h) or its embedded table of precomputed embeddings;
// `label` names the file in the error when it has neither.
std::unique_ptr<TextEncoder> embedded_text_encoder(const ModelFile& file, const std::string& label);

}  // namespace stmc::model
