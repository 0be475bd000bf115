// GloVe word vectors (../shared/text/README.md): loading the text format (plain or .xz), word
// lookup with documented out-of-vocabulary handling, and the vocabulary subset that a model file
// stores so that generation needs nothing from ../shared (docs/data.md, "Text tokens").
//
// OOV handling (lookup()): a token is looked up as is; if absent, these normalisations are tried
// in order and the first known word is used:
//   1. possessive "'s" / "s'" stripped;
//   2. plural and verb endings: "-ies" -> "-y", "-es" -> "", "-s" -> "", "-ing" -> "" / "-e",
//      "-ed" -> "" / "-e", doubled consonant before "-ing"/"-ed" undoubled ("hopping" -> "hop");
//   3. British spellings "-our" -> "-or", "-ise" -> "-ize";
//   4. aliases for words our GloVe file lacks: "a" -> "an", "i" -> "me".
// A token still unknown maps to kUnknownToken: the text encoder gives it the zero vector and
// its own flag, so a model can learn one UNK embedding for it; it is never dropped, so the
// number of tokens and their positions are those of the text.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

namespace stmc::io {
class SafeTensors;
}

namespace stmc::text {

inline constexpr int kUnknownToken = -1;

class WordVectors {
 public:
  WordVectors() = default;
  WordVectors(std::vector<std::string> words, std::vector<float> vectors, int dim);

  // GloVe text format: one word per line, then `dim` space-separated floats. A path ending in
  // ".xz" is decompressed in memory (liblzma). Throws Error(kIo) / Error(kFormat) naming the
  // file and line (a wrong number of values, a duplicate word, a non-number).
  static WordVectors load(const std::string& path);
  static WordVectors parse(const std::string& text, const std::string& label = "<memory>");

  int dim() const { return dim_; }
  int size() const { return static_cast<int>(words_.size()); }
  const std::vector<std::string>& words() const { return words_; }
  const float* vector(int id) const { return &vectors_[static_cast<size_t>(id) * dim_]; }
  // Index of the exact word, or kUnknownToken.
  int find(const std::string& word) const;
  // Index of the token after the OOV normalisations above, or kUnknownToken.
  int lookup(const std::string& token) const;

  // The words of `keep` that are known (exactly or after normalisation: the normalised word is
  // what is kept), in first-seen order, without duplicates.
  WordVectors subset(const std::vector<std::string>& keep) const;
  // The first n words (GloVe files are in frequency order).
  std::vector<std::string> first_words(int n) const;

  // Stored in a model file as "<prefix>.words" (U8: the words joined by '\n') and
  // "<prefix>.vectors" (F32 [N, dim]).
  void add_to(io::SafeTensors* st, const std::string& prefix) const;
  static WordVectors from(const io::SafeTensors& st, const std::string& prefix);

 private:
  void build_index(const std::string& label);
  std::vector<std::string> words_;
  std::vector<float> vectors_;  // [N, dim]
  int dim_ = 0;
  std::unordered_map<std::string, int> index_;
};

// Reads a whole file, decompressing it when its name ends in ".xz". Throws Error(kIo/kFormat).
std::string read_maybe_xz(const std::string& path);

}  // namespace stmc::text
