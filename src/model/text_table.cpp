#include "model/text_table.h"

#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "stmc/error.h"

namespace stmc::model {

namespace {

std::vector<std::string> parse_texts(const std::string& json_text, const std::string& label) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::exception& e) {
    throw_format(label + ": not valid JSON: " + e.what());
  }
  if (j.is_object() && j.contains("texts")) j = j["texts"];
  if (!j.is_array()) throw_format(label + ": expected {\"texts\": [...]} or a JSON array of texts");
  std::vector<std::string> out;
  for (size_t i = 0; i < j.size(); ++i) {
    if (!j[i].is_string()) throw_format(label + ": text " + std::to_string(i) + " is not a string");
    out.push_back(j[i].get<std::string>());
  }
  return out;
}

}  // namespace

TextTable::TextTable(std::vector<std::string> texts, std::vector<float> emb, int64_t n_tokens,
                     int64_t dim, std::vector<int64_t> lengths, std::string label)
    : texts_(std::move(texts)),
      emb_(std::move(emb)),
      n_tokens_(n_tokens),
      dim_(dim),
      lengths_(std::move(lengths)),
      label_(std::move(label)) {
  const int64_t n = size();
  if (n_tokens_ < 1 || dim_ < 1) throw_format(label_ + ": embedding table with empty rows");
  if (static_cast<int64_t>(emb_.size()) != n * n_tokens_ * dim_)
    throw_format(label_ + ": " + std::to_string(n) + " texts but " +
                 std::to_string(emb_.size() / static_cast<size_t>(n_tokens_ * dim_)) +
                 " embedding rows: the texts and rows must be in the same order, one per row");
  if (lengths_.empty()) lengths_.assign(static_cast<size_t>(n), n_tokens_);
  if (static_cast<int64_t>(lengths_.size()) != n)
    throw_format(label_ + ": 'length' must have one entry per text");
  for (int64_t i = 0; i < n; ++i) {
    const int64_t l = lengths_[static_cast<size_t>(i)];
    if (l < 1 || l > n_tokens_)
      throw_format(label_ + ": row " + std::to_string(i) + " has length " + std::to_string(l) +
                   " outside 1.." + std::to_string(n_tokens_));
    if (!index_.emplace(texts_[static_cast<size_t>(i)], i).second)
      throw_format(label_ + ": text \"" + texts_[static_cast<size_t>(i)] +
                   "\" appears twice (rows " + std::to_string(index_[texts_[i]]) + " and " +
                   std::to_string(i) + ")");
    // Tokens beyond the length are padding: keep them zero as the reference masks them.
    float* r = emb_.data() + i * n_tokens_ * dim_;
    std::fill(r + l * dim_, r + n_tokens_ * dim_, 0.0f);
  }
}

TextTable TextTable::from_tensors(const io::SafeTensors& st, const std::string& prefix,
                                  std::vector<std::string> texts, const std::string& label) {
  const std::string name = prefix + "emb";
  if (!st.has(name)) throw_format(label + ": no text-embedding tensor \"" + name + "\"");
  const io::TensorData& e = st.get(name);
  int64_t k = 1, d = 0;
  if (e.shape.size() == 2) {
    d = e.shape[1];
  } else if (e.shape.size() == 3) {
    k = e.shape[1];
    d = e.shape[2];
  } else {
    throw_format(label + ": \"" + name + "\" must be [n, D] or [n, K, D]");
  }
  if (e.dtype != io::DType::kF32 && e.dtype != io::DType::kF64 && e.dtype != io::DType::kF16 &&
      e.dtype != io::DType::kBF16)
    throw_format(label + ": \"" + name + "\" must hold floats");
  std::vector<int64_t> lengths;
  if (st.has(prefix + "length")) lengths = st.get(prefix + "length").to_i64();
  return TextTable(std::move(texts), e.to_f32(), k, d, std::move(lengths), label);
}

TextTable TextTable::load(const std::string& path, const std::string& texts_json) {
  const io::SafeTensors st = io::SafeTensors::load(path);
  std::vector<std::string> texts;
  if (!texts_json.empty()) {
    texts = parse_texts(core::read_file(texts_json), texts_json);
  } else {
    const std::string sidecar = std::filesystem::path(path).replace_extension(".json").string();
    auto it = st.metadata().find("texts");
    if (std::filesystem::exists(sidecar)) {
      texts = parse_texts(core::read_file(sidecar), sidecar);
    } else if (it != st.metadata().end()) {
      texts = parse_texts(it->second, path + " (metadata \"texts\")");
    } else {
      throw_invalid(path +
                    ": the texts of the embedding table are missing: put them, in row "
                    "order, in " +
                    sidecar + " as {\"texts\": [...]}");
    }
  }
  return from_tensors(st, "", std::move(texts), path);
}

void TextTable::add_to(io::SafeTensors& st, const std::string& prefix) const {
  if (n_tokens_ == 1) {
    st.add(prefix + "emb", io::TensorData::from_f32({size(), dim_}, emb_));
  } else {
    st.add(prefix + "emb", io::TensorData::from_f32({size(), n_tokens_, dim_}, emb_));
    st.add(prefix + "length", io::TensorData::from_i64({size()}, lengths_));
  }
}

int64_t TextTable::row(const std::string& text) const {
  auto it = index_.find(text);
  if (it == index_.end())
    throw_invalid("text \"" + text + "\" is not in the text-embedding table " + label_ + " (" +
                  std::to_string(size()) +
                  " texts). Precomputed embeddings only cover the texts they were made for: "
                  "compute this text's embedding with the model's text encoder, append the row "
                  "to the table's 'emb' tensor and the text to its texts list (same order), "
                  "then rebuild the model file with `stmc convert ... --text-table`");
  return it->second;
}

}  // namespace stmc::model
