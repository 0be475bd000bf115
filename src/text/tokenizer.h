// Text -> word tokens for the GloVe text encoder (docs/data.md, "Text tokens").
//   - lower-cased (ASCII);
//   - letters and digits form words; every other character separates words, and punctuation
//     marks (, . ; : ! ?) are dropped, as is any other symbol;
//   - hyphens and slashes split words ("left-hand" -> left, hand; "run/jog" -> run, jog);
//   - an apostrophe inside a word is kept ("person's", the OOV step strips "'s");
//   - a number glued to letters is split ("90deg" -> 90, deg); numbers 0..9999 are spelled out
//     in words ("180" -> one hundred eighty), because our GloVe file has no digit tokens (its
//     source package dropped them, and "a" and "i" too: see WordVectors::lookup).
#pragma once

#include <string>
#include <vector>

#include "text/word_vectors.h"

namespace stmc::text {

std::vector<std::string> tokenize(const std::string& text);

// The tokens of a text as vector ids (kUnknownToken for OOV words), at most `max_tokens`
// (the rest is cut and reported by `truncated`).
struct EncodedText {
  std::vector<std::string> tokens;
  std::vector<int> ids;
  std::vector<std::string> unknown;  // the OOV tokens, for a warning
  bool truncated = false;
};
EncodedText encode_text(const WordVectors& wv, const std::string& text, int max_tokens);

// [L, dim] vectors of an encoded text; unknown tokens get zeros. `mask` (if given) gets L
// true values padded with false up to `pad_to` rows (and the output is padded with zeros).
std::vector<float> token_vectors(const WordVectors& wv, const EncodedText& enc, int pad_to,
                                 std::vector<uint8_t>* mask = nullptr);

// The vocabulary a model needs: every token of `texts` (captions, the atomic texts), plus the
// `top_n` most frequent GloVe words and the words listed in `extra`, as known to `glove`.
// Tokens not in GloVe are returned in `missing` (sorted, unique).
WordVectors build_vocabulary(const WordVectors& glove, const std::vector<std::string>& texts,
                             int top_n, const std::vector<std::string>& extra,
                             std::vector<std::string>* missing = nullptr);

}  // namespace stmc::text
