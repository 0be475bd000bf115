// A table of precomputed text embeddings: rows of raw (unnormalized) embeddings and the texts
// they belong to, "" (the unconditional input) included. This is how the reference's
// precomputed CLIP embeddings (spec §7) and golden `text_embeddings.*` are stored, and how users
// bring embeddings made elsewhere. Torch-free.
//
// File form: a safetensors file with `emb` float [n, D] (one token per text) or [n, K, D] with
// `length` int [n] (tokens used per text), and the texts in row order either in a sidecar JSON
// (`{"texts": [...]}` or a bare array; default: the same path with extension .json) or in the
// safetensors metadata key "texts" as a JSON array.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "io/safetensors.h"

namespace stmc::model {

class TextTable {
 public:
  // emb: [n, K, D] row-major floats; lengths: tokens used per row (1..K).
  TextTable(std::vector<std::string> texts, std::vector<float> emb, int64_t n_tokens, int64_t dim,
            std::vector<int64_t> lengths, std::string label);

  // `texts_json` empty: the metadata key "texts", else <path without extension>.json.
  static TextTable load(const std::string& path, const std::string& texts_json = "");
  // From tensors `<prefix>emb` (+ `<prefix>length`) and the texts (e.g. embedded in a model).
  static TextTable from_tensors(const io::SafeTensors& st, const std::string& prefix,
                                std::vector<std::string> texts, const std::string& label);
  // Adds `<prefix>emb` / `<prefix>length` to `st`.
  void add_to(io::SafeTensors& st, const std::string& prefix) const;

  bool contains(const std::string& text) const { return index_.count(text) != 0; }
  // Row of `text`; throws Error(kInvalidInput) naming the text, the table and how to add it.
  int64_t row(const std::string& text) const;
  // [K, D] floats of row r (zero beyond the row's length) and its length.
  const float* row_data(int64_t r) const { return emb_.data() + r * n_tokens_ * dim_; }
  int64_t row_length(int64_t r) const { return lengths_[static_cast<size_t>(r)]; }

  const std::vector<std::string>& texts() const { return texts_; }
  int64_t size() const { return static_cast<int64_t>(texts_.size()); }
  int64_t n_tokens() const { return n_tokens_; }
  int64_t dim() const { return dim_; }
  const std::string& label() const { return label_; }

 private:
  std::vector<std::string> texts_;
  std::vector<float> emb_;
  int64_t n_tokens_, dim_;
  std::vector<int64_t> lengths_;
  std::string label_;
  std::unordered_map<std::string, int64_t> index_;
};

}  // namespace stmc::model
