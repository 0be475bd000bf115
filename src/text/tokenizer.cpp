#include "text/tokenizer.h"

#include <algorithm>
#include <cctype>
#include <set>

#include "stmc/error.h"

namespace stmc::text {
namespace {

void spell_number(int n, std::vector<std::string>* out) {
  static const char* kOnes[] = {"zero",    "one",     "two",       "three",    "four",
                                "five",    "six",     "seven",     "eight",    "nine",
                                "ten",     "eleven",  "twelve",    "thirteen", "fourteen",
                                "fifteen", "sixteen", "seventeen", "eighteen", "nineteen"};
  static const char* kTens[] = {"",      "",      "twenty",  "thirty", "forty",
                                "fifty", "sixty", "seventy", "eighty", "ninety"};
  if (n >= 1000) {
    spell_number(n / 1000, out);
    out->emplace_back("thousand");
    n %= 1000;
    if (n == 0) return;
  }
  if (n >= 100) {
    out->emplace_back(kOnes[n / 100]);
    out->emplace_back("hundred");
    n %= 100;
    if (n == 0) return;
  }
  if (n < 20) {
    out->emplace_back(kOnes[n]);
  } else {
    out->emplace_back(kTens[n / 10]);
    if (n % 10) out->emplace_back(kOnes[n % 10]);
  }
}

}  // namespace

std::vector<std::string> tokenize(const std::string& text) {
  std::vector<std::string> out;
  std::string cur;
  auto flush = [&] {
    while (!cur.empty() && cur.back() == '\'') cur.pop_back();
    if (!cur.empty() && std::isdigit(static_cast<unsigned char>(cur[0])) && cur.size() <= 4)
      spell_number(std::stoi(cur), &out);
    else if (!cur.empty())
      out.push_back(cur);
    cur.clear();
  };
  for (size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (std::isalpha(c)) {
      if (!cur.empty() && std::isdigit(static_cast<unsigned char>(cur.back()))) flush();
      cur += static_cast<char>(std::tolower(c));
    } else if (std::isdigit(c)) {
      if (!cur.empty() && !std::isdigit(static_cast<unsigned char>(cur.back()))) flush();
      cur += static_cast<char>(c);
    } else if (c == '\'' && !cur.empty() && i + 1 < text.size() &&
               std::isalpha(static_cast<unsigned char>(text[i + 1]))) {
      cur += '\'';
    } else {
      flush();
    }
  }
  flush();
  return out;
}

EncodedText encode_text(const WordVectors& wv, const std::string& text, int max_tokens) {
  EncodedText e;
  e.tokens = tokenize(text);
  if (max_tokens >= 0 && static_cast<int>(e.tokens.size()) > max_tokens) {
    e.tokens.resize(static_cast<size_t>(max_tokens));
    e.truncated = true;
  }
  for (const auto& t : e.tokens) {
    const int id = wv.lookup(t);
    e.ids.push_back(id);
    if (id == kUnknownToken) e.unknown.push_back(t);
  }
  return e;
}

std::vector<float> token_vectors(const WordVectors& wv, const EncodedText& enc, int pad_to,
                                 std::vector<uint8_t>* mask) {
  const int n = static_cast<int>(enc.ids.size());
  const int rows = std::max(n, pad_to);
  const int d = wv.dim();
  std::vector<float> out(static_cast<size_t>(rows) * d, 0.0f);
  for (int i = 0; i < n; ++i)
    if (enc.ids[i] != kUnknownToken)
      std::copy(wv.vector(enc.ids[i]), wv.vector(enc.ids[i]) + d,
                out.begin() + static_cast<long>(i) * d);
  if (mask) {
    mask->assign(static_cast<size_t>(rows), 0);
    std::fill(mask->begin(), mask->begin() + n, 1);
  }
  return out;
}

WordVectors build_vocabulary(const WordVectors& glove, const std::vector<std::string>& texts,
                             int top_n, const std::vector<std::string>& extra,
                             std::vector<std::string>* missing) {
  std::vector<std::string> keep;
  std::set<std::string> miss;
  for (const auto& t : texts)
    for (const auto& tok : tokenize(t)) {
      keep.push_back(tok);
      if (glove.lookup(tok) == kUnknownToken) miss.insert(tok);
    }
  for (const auto& w : extra) {
    keep.push_back(w);
    if (glove.lookup(w) == kUnknownToken) miss.insert(w);
  }
  // Frequent words that the tokenizer can produce (GloVe also lists punctuation marks).
  for (const auto& w : glove.first_words(top_n)) {
    const auto toks = tokenize(w);
    if (toks.size() == 1 && toks[0] == w) keep.push_back(w);
  }
  if (missing) missing->assign(miss.begin(), miss.end());
  return glove.subset(keep);
}

}  // namespace stmc::text
