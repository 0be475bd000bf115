// OpenAI CLIP's byte-level BPE tokenizer (openai/CLIP clip/simple_tokenizer.py and
// clip.tokenize), natively: the ids are those of the Python code, exactly
// (../shared/golden/clip/tokens.json; the spec is that folder's README, "Tokenizer").
//
// encode(text) does, in order:
//   1. ftfy.fix_text: NOT done (ftfy is not available in C++). This is the identity shim of the
//      goldens: every text of tokens.json's main cases tokenizes the same with and without ftfy.
//      Real ftfy changes the tokens of texts with curly quotes, fullwidth letters, ligatures,
//      NFD accents, mojibake, triple-escaped HTML or U+000B (tokens.json "ftfy_sensitive"): on
//      those we give the identity shim's ids, which for all 8 of them differ from real CLIP's.
//   2. html.unescape twice (Python's rules: numeric references with the spec's replacements,
//      the HTML5 named references, legacy names without ';', longest-prefix match), strip().
//   3. runs of the `regex` module's \s (Unicode White_Space) -> ' ', strip() (Python isspace:
//      White_Space plus U+001C..U+001F), Python str.lower() (full lowercasing: final sigma,
//      U+0130 -> "i\u0307").
//   4. the pre-tokenizer regex <|startoftext|>|<|endoftext|>|'s|'t|'re|'ve|'m|'ll|'d|
//      [\p{L}]+|[\p{N}]|[^\s\p{L}\p{N}]+ (IGNORECASE: literals compare by simple case folding,
//      so "'\u017f" is a contraction; the negated class also excludes U+0345, whose case
//      variants are letters: it is dropped).
//   5. each pre-token's UTF-8 bytes -> BPE by merge rank; the two special-token strings map to
//      their ids directly.
// Unicode properties, case mapping and folding come from ICU (libicu-dev).
//
// Thread-safe: a tokenizer is immutable after construction except for its per-word BPE cache,
// which is guarded by a mutex. Copies share the vocabulary and the cache.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace stmc::text {

class ClipTokenizer {
 public:
  static constexpr int kNumMerges = 48894;  // lines 2..48895 of the merges file
  static constexpr int kVocabSize = 49408;  // 256 bytes + 256 bytes</w> + merges + 2 specials
  static constexpr int kSotToken = 49406;   // <|startoftext|>
  static constexpr int kEotToken = 49407;   // <|endoftext|>
  static constexpr int kContextLength = 77;

  // From bpe_simple_vocab_16e6.txt.gz (gzip; zlib is already linked): Error(kIo) when the file
  // cannot be read, Error(kFormat) when it is not gzip or not a merges file.
  static ClipTokenizer from_gz_file(const std::string& path);
  // ... or from the merges text itself (the decompressed file's content, as merges_text()
  // returns it). `label` names the source in errors. Bad/short files throw
  // stmc::Error(kFormat) naming the line. Only the first 48895 lines are used (as in Python);
  // the rest of the file is kept in merges_text() but not read.
  static ClipTokenizer from_merges_text(const std::string& text, const std::string& label);

  // The text the tokenizer was built from, to embed in a model file and rebuild with
  // from_merges_text.
  const std::string& merges_text() const;

  // SimpleTokenizer().encode(text): the raw BPE ids (no start/end token). Throws
  // Error(kInvalidInput) when `utf8` is not valid UTF-8.
  std::vector<int> encode(const std::string& utf8) const;
  // clip.tokenize(text, context_length, truncate=true): [sot] + bpe + [eot], truncated to
  // context_length with the last id set to eot, zero-padded. context_length >= 1.
  std::vector<int64_t> tokenize(const std::string& utf8, int context_length = 77) const;

  // The vocabulary strings of ids (for inspection): e.g. "walk</w>", in the byte-to-unicode
  // alphabet (a space is "\u0120"). Throws Error(kInvalidInput) for an id out of range.
  std::string piece(int id) const;
  int sot_token() const { return kSotToken; }
  int eot_token() const { return kEotToken; }
  int vocab_size() const { return kVocabSize; }

  // Steps 1-3 of encode (the text the pre-tokenizer sees), as UTF-8.
  static std::string clean_text(const std::string& utf8);
  // Step 4 on a cleaned text: the pre-tokens, as UTF-8.
  static std::vector<std::string> pre_tokenize(const std::string& cleaned_utf8);

  // The number of words in the BPE cache (for tests and statistics) and a way to empty it.
  size_t cache_size() const;
  void clear_cache() const;

  struct Impl;  // the vocabulary, the merge ranks and the cache (clip_tokenizer.cpp)

 private:
  explicit ClipTokenizer(std::shared_ptr<Impl> impl) : impl_(std::move(impl)) {}
  std::shared_ptr<Impl> impl_;
};

// Python's html.unescape(s) (once), on UTF-8 text (which must be valid).
std::string html_unescape(const std::string& utf8);

// argmax of the ids (the first eot when present): where CLIP pools. Throws
// Error(kInvalidInput) for an empty vector.
int clip_eot_index(const std::vector<int64_t>& tokens);

}  // namespace stmc::text
