// Text conditioning behind one interface (spec §7): texts in, raw (unnormalized) token
// embeddings + token mask out; the model's text normalizer is applied afterwards by the caller
// (MdmModel::normalize_text). The empty text "" is the unconditional input.
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

#include "model/text_table.h"

namespace stmc::model {

struct TextTokens {
  torch::Tensor tokens;  // [N, K, D] float32 raw embeddings, zero on padded tokens
  torch::Tensor mask;    // [N, K] bool, true = real token
};

class TextEncoder {
 public:
  virtual ~TextEncoder() = default;
  // All texts are checked before any work: an unsupported text throws Error(kInvalidInput)
  // naming it. K is the largest token count among `texts`.
  virtual TextTokens encode(const std::vector<std::string>& texts) const = 0;
  virtual int64_t dim() const = 0;
  virtual int64_t max_tokens() const = 0;
};

// Looks texts up in a table of precomputed embeddings (e.g. CLIP made elsewhere).
class TableTextEncoder : public TextEncoder {
 public:
  explicit TableTextEncoder(TextTable table) : table_(std::move(table)) {}
  TextTokens encode(const std::vector<std::string>& texts) const override;
  int64_t dim() const override { return table_.dim(); }
  int64_t max_tokens() const override { return table_.n_tokens(); }
  const TextTable& table() const { return table_; }

 private:
  TextTable table_;
};

}  // namespace stmc::model
