#include "model/text_encoder.h"

#include <algorithm>
#include <cstring>

namespace stmc::model {

TextTokens TableTextEncoder::encode(const std::vector<std::string>& texts) const {
  std::vector<int64_t> rows;
  rows.reserve(texts.size());
  int64_t k = 1;
  for (const auto& t : texts) {  // throws on the first unknown text, before any work
    rows.push_back(table_.row(t));
    k = std::max(k, table_.row_length(rows.back()));
  }
  const int64_t n = static_cast<int64_t>(texts.size()), d = table_.dim();
  TextTokens out{torch::zeros({n, k, d}, torch::kFloat32), torch::zeros({n, k}, torch::kBool)};
  float* dst = out.tokens.data_ptr<float>();
  bool* m = out.mask.data_ptr<bool>();
  for (int64_t i = 0; i < n; ++i) {
    const int64_t len = table_.row_length(rows[static_cast<size_t>(i)]);
    std::memcpy(dst + i * k * d, table_.row_data(rows[static_cast<size_t>(i)]),
                static_cast<size_t>(len * d) * sizeof(float));
    std::fill(m + i * k, m + i * k + len, true);
  }
  return out;
}

}  // namespace stmc::model
