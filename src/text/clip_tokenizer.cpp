// OpenAI CLIP's BPE tokenizer (see clip_tokenizer.h for the steps and what is not done).
//
// Unicode facts come from ICU (libicu-dev, Unicode 15 in Debian bookworm's ICU 72); Python 3.11's
// str methods use Unicode 14 and the `regex` module 2022.10.31 Unicode 15, so only characters new
// in Unicode 15 could be treated differently. Which predicate is which:
//   - Python str.strip()/isspace(): bidirectional class WS, B or S, or category Zs. That is the
//     White_Space property plus U+001C..U+001F (and without U+200B, which is neither);
//   - the `regex` module's \s: the White_Space property (so U+001C..U+001F are not \s: they are
//     kept by whitespace_clean's re.sub, stripped only at the ends, and end up as symbols);
//   - \p{L} / \p{N}: general categories L* / N* (Nl and No included: U+216B, U+00BD);
//   - str.lower(): ICU's full lowercasing in the root locale (SpecialCasing's unconditional
//     mappings and the Final_Sigma context, which is what CPython implements).
#include "text/clip_tokenizer.h"

#include <unicode/uchar.h>
#include <unicode/ustring.h>
#include <unicode/utf16.h>
#include <zlib.h>

#include <algorithm>
#include <climits>
#include <cstring>
#include <mutex>
#include <string_view>
#include <unordered_map>

#include "core/file_util.h"
#include "core/py_text.h"
#include "stmc/error.h"

namespace stmc::text {

namespace {

struct HtmlEntity {
  const char* name;
  const char* value;
};
struct HtmlCharref {
  char32_t number;
  const char* value;
};
#include "text/html_entities_data.inc"

// ---------------------------------------------------------------------------------- UTF-8

void append_utf8(std::string& out, char32_t c) {
  if (c < 0x80) {
    out += static_cast<char>(c);
  } else if (c < 0x800) {
    out += static_cast<char>(0xC0 | (c >> 6));
    out += static_cast<char>(0x80 | (c & 0x3F));
  } else if (c < 0x10000) {
    out += static_cast<char>(0xE0 | (c >> 12));
    out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (c & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (c >> 18));
    out += static_cast<char>(0x80 | ((c >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (c & 0x3F));
  }
}

std::string to_utf8(const char32_t* s, size_t n) {
  std::string out;
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) append_utf8(out, s[i]);
  return out;
}
std::string to_utf8(const std::u32string& s) {
  return to_utf8(s.data(), s.size());
}

// Decodes UTF-8 that core::find_invalid_utf8 accepted.
std::u32string decode_valid_utf8(std::string_view s) {
  std::u32string out;
  out.reserve(s.size());
  size_t i = 0;
  while (i < s.size()) {
    const auto b = static_cast<unsigned char>(s[i]);
    char32_t c;
    int extra;
    if (b < 0x80) {
      c = b;
      extra = 0;
    } else if (b < 0xE0) {
      c = b & 0x1F;
      extra = 1;
    } else if (b < 0xF0) {
      c = b & 0x0F;
      extra = 2;
    } else {
      c = b & 0x07;
      extra = 3;
    }
    for (int k = 1; k <= extra; ++k) c = (c << 6) | (static_cast<unsigned char>(s[i + k]) & 0x3F);
    out += c;
    i += 1 + extra;
  }
  return out;
}

// A short printable form of a text for error messages: at most 80 bytes, control and
// non-UTF-8 bytes as \xNN.
std::string quote_for_error(std::string_view s) {
  std::string out = "\"";
  const size_t n = std::min<size_t>(s.size(), 80);
  for (size_t i = 0; i < n; ++i) {
    const auto b = static_cast<unsigned char>(s[i]);
    if (b >= 0x20 && b < 0x7F && b != '"' && b != '\\') {
      out += static_cast<char>(b);
    } else {
      static const char* hex = "0123456789abcdef";
      out += "\\x";
      out += hex[b >> 4];
      out += hex[b & 15];
    }
  }
  out += "\"";
  if (s.size() > n) out += "... (" + std::to_string(s.size()) + " bytes)";
  return out;
}

std::u32string decode_text(const std::string& utf8) {
  if (const auto bad = core::find_invalid_utf8(utf8)) {
    throw_invalid("CLIP tokenizer: the text is not valid UTF-8 (at byte " + std::to_string(*bad) +
                  "): " + quote_for_error(utf8));
  }
  return decode_valid_utf8(utf8);
}

// ------------------------------------------------------------------------ Unicode predicates

// Python's str.isspace() (what str.strip() removes).
bool py_isspace(char32_t c) {
  if (c < 0x80) return (c >= 0x09 && c <= 0x0D) || (c >= 0x1C && c <= 0x20);
  if (u_charType(static_cast<UChar32>(c)) == U_SPACE_SEPARATOR) return true;
  const UCharDirection d = u_charDirection(static_cast<UChar32>(c));
  return d == U_WHITE_SPACE_NEUTRAL || d == U_BLOCK_SEPARATOR || d == U_SEGMENT_SEPARATOR;
}

// The `regex` module's \s (Unicode White_Space).
bool re_isspace(char32_t c) {
  if (c < 0x80) return (c >= 0x09 && c <= 0x0D) || c == 0x20;
  return u_hasBinaryProperty(static_cast<UChar32>(c), UCHAR_WHITE_SPACE) != 0;
}

bool is_letter(char32_t c) {
  if (c < 0x80) return (c | 0x20) >= 'a' && (c | 0x20) <= 'z';
  return (U_MASK(u_charType(static_cast<UChar32>(c))) & U_GC_L_MASK) != 0;
}

bool is_number(char32_t c) {
  if (c < 0x80) return c >= '0' && c <= '9';
  return (U_MASK(u_charType(static_cast<UChar32>(c))) & U_GC_N_MASK) != 0;
}

// Simple case folding (the regex module's IGNORECASE for literals, without FULLCASE).
char32_t fold(char32_t c) {
  if (c < 0x80) return (c >= 'A' && c <= 'Z') ? c + 32 : c;
  return static_cast<char32_t>(u_foldCase(static_cast<UChar32>(c), U_FOLD_CASE_DEFAULT));
}

// [^\s\p{L}\p{N}] under IGNORECASE: the `regex` module rejects a character when a case variant
// of it is in the set, so U+0345 (Mn, folds to the letter U+03B9) is in no class at all and is
// skipped. Checked for every code point against regex 2022.10.31.
bool is_symbol(char32_t c) {
  if (re_isspace(c) || is_letter(c) || is_number(c)) return false;
  if (c < 0x80) return true;
  const char32_t f = fold(c);
  return !is_letter(f) && !is_number(f);
}

// Python's str.lower() of the whole text (the Final_Sigma context needs the whole text).
std::u32string py_lower(const std::u32string& s) {
  bool ascii = true;
  for (char32_t c : s) ascii = ascii && c < 0x80;
  if (ascii) {
    std::u32string out = s;
    for (char32_t& c : out)
      if (c >= 'A' && c <= 'Z') c += 32;
    return out;
  }
  std::u16string src;
  src.reserve(s.size() + 8);
  for (char32_t c : s) {
    if (c < 0x10000) {
      src += static_cast<char16_t>(c);
    } else {
      src += static_cast<char16_t>(U16_LEAD(c));
      src += static_cast<char16_t>(U16_TRAIL(c));
    }
  }
  std::u16string dst(src.size() * 2 + 16, u'\0');
  for (int attempt = 0; attempt < 2; ++attempt) {
    UErrorCode err = U_ZERO_ERROR;
    const int32_t n = u_strToLower(
        reinterpret_cast<UChar*>(dst.data()), static_cast<int32_t>(dst.size()),
        reinterpret_cast<const UChar*>(src.data()), static_cast<int32_t>(src.size()), "", &err);
    if (err == U_BUFFER_OVERFLOW_ERROR && attempt == 0) {
      dst.assign(static_cast<size_t>(n), u'\0');
      continue;
    }
    if (U_FAILURE(err))
      throw_internal(std::string("CLIP tokenizer: u_strToLower: ") + u_errorName(err));
    dst.resize(static_cast<size_t>(n));
    break;
  }
  std::u32string out;
  out.reserve(dst.size());
  for (size_t i = 0; i < dst.size(); ++i) {
    const char16_t u = dst[i];
    if (U16_IS_LEAD(u) && i + 1 < dst.size() && U16_IS_TRAIL(dst[i + 1])) {
      out += static_cast<char32_t>(U16_GET_SUPPLEMENTARY(u, dst[i + 1]));
      ++i;
    } else {
      out += u;
    }
  }
  return out;
}

// --------------------------------------------------------------------------- html.unescape

const HtmlEntity* find_entity(std::string_view name) {
  const auto* begin = std::begin(kHtmlEntities);
  const auto* end = std::end(kHtmlEntities);
  const auto* it = std::lower_bound(begin, end, name, [](const HtmlEntity& e, std::string_view n) {
    return std::string_view(e.name) < n;
  });
  if (it != end && std::string_view(it->name) == name) return it;
  return nullptr;
}

void append_utf8_value(std::u32string& out, const char* utf8) {
  out += decode_valid_utf8(utf8);
}

// html._replace_charref for a numeric reference (`num` saturates above 0x10FFFF).
void append_numeric_charref(std::u32string& out, uint32_t num) {
  const auto* begin = std::begin(kHtmlInvalidCharrefs);
  const auto* end = std::end(kHtmlInvalidCharrefs);
  const auto* it = std::lower_bound(begin, end, num,
                                    [](const HtmlCharref& r, uint32_t n) { return r.number < n; });
  if (it != end && it->number == num) {
    append_utf8_value(out, it->value);
    return;
  }
  if ((num >= 0xD800 && num <= 0xDFFF) || num > 0x10FFFF) {
    out += U'\uFFFD';
    return;
  }
  if (std::binary_search(std::begin(kHtmlInvalidCodepoints), std::end(kHtmlInvalidCodepoints),
                         static_cast<char32_t>(num))) {
    return;
  }
  out += static_cast<char32_t>(num);
}

// html._replace_charref for a named reference: `name` is what [^\t\n\f <&#;]{1,32};? matched.
void append_named_charref(std::u32string& out, const char32_t* name, size_t n) {
  // The entity names are ASCII: only the ASCII head of `name` can match.
  size_t ascii = 0;
  while (ascii < n && name[ascii] < 0x80) ++ascii;
  std::string head(ascii, '\0');
  for (size_t i = 0; i < ascii; ++i) head[i] = static_cast<char>(name[i]);
  if (ascii == n) {
    if (const HtmlEntity* e = find_entity(head)) {
      append_utf8_value(out, e->value);
      return;
    }
  }
  // The longest prefix of at least 2 characters that is a name (as Python: len(s)-1 down to 2).
  for (size_t x = std::min(n - 1, ascii); x >= 2; --x) {
    if (const HtmlEntity* e = find_entity(std::string_view(head).substr(0, x))) {
      append_utf8_value(out, e->value);
      out.append(name + x, n - x);
      return;
    }
  }
  out += U'&';
  out.append(name, n);
}

bool is_ascii_digit(char32_t c) {
  return c >= '0' && c <= '9';
}
int hex_value(char32_t c) {
  if (c >= '0' && c <= '9') return static_cast<int>(c - '0');
  if (c >= 'a' && c <= 'f') return static_cast<int>(c - 'a' + 10);
  if (c >= 'A' && c <= 'F') return static_cast<int>(c - 'A' + 10);
  return -1;
}
bool is_charref_name_char(char32_t c) {
  return !(c == '\t' || c == '\n' || c == '\f' || c == ' ' || c == '<' || c == '&' || c == '#' ||
           c == ';');
}

// html.unescape: re.sub of &(#[0-9]+;?|#[xX][0-9a-fA-F]+;?|[^\t\n\f <&#;]{1,32};?).
std::u32string html_unescape32(const std::u32string& s) {
  if (s.find(U'&') == std::u32string::npos) return s;
  std::u32string out;
  out.reserve(s.size());
  const size_t n = s.size();
  size_t i = 0;
  while (i < n) {
    if (s[i] != U'&') {
      out += s[i++];
      continue;
    }
    const size_t j = i + 1;
    if (j < n && s[j] == U'#') {
      const bool hex =
          j + 2 < n && (s[j + 1] == U'x' || s[j + 1] == U'X') && hex_value(s[j + 2]) >= 0;
      const bool dec = j + 1 < n && is_ascii_digit(s[j + 1]);
      if (!hex && !dec) {  // the name alternative cannot start with '#'
        out += s[i++];
        continue;
      }
      size_t k = hex ? j + 2 : j + 1;
      uint32_t num = 0;
      const uint32_t base = hex ? 16 : 10;
      for (; k < n && (hex ? hex_value(s[k]) >= 0 : is_ascii_digit(s[k])); ++k) {
        if (num <= 0x10FFFF) num = num * base + static_cast<uint32_t>(hex_value(s[k]));
      }
      if (k < n && s[k] == U';') ++k;
      append_numeric_charref(out, num);
      i = k;
      continue;
    }
    size_t k = j;
    while (k < n && k - j < 32 && is_charref_name_char(s[k])) ++k;
    if (k == j) {
      out += s[i++];
      continue;
    }
    if (k < n && s[k] == U';') ++k;
    append_named_charref(out, s.data() + j, k - j);
    i = k;
  }
  return out;
}

// -------------------------------------------------------------------------------- cleaning

std::u32string py_strip(const std::u32string& s) {
  size_t b = 0, e = s.size();
  while (b < e && py_isspace(s[b])) ++b;
  while (e > b && py_isspace(s[e - 1])) --e;
  return s.substr(b, e - b);
}

// basic_clean (without ftfy), whitespace_clean, lower().
std::u32string clean32(const std::u32string& text) {
  const std::u32string t = py_strip(html_unescape32(html_unescape32(text)));
  std::u32string w;
  w.reserve(t.size());
  for (size_t i = 0; i < t.size();) {
    if (re_isspace(t[i])) {
      while (i < t.size() && re_isspace(t[i])) ++i;
      w += U' ';
    } else {
      w += t[i++];
    }
  }
  return py_lower(py_strip(w));
}

// ------------------------------------------------------------------------- pre-tokenizer

struct Span {
  size_t begin, length;
};

// Does the literal `lit` (lower-case ASCII) match s at pos, ignoring case?
bool match_literal(const std::u32string& s, size_t pos, std::string_view lit) {
  if (s.size() - pos < lit.size()) return false;
  for (size_t k = 0; k < lit.size(); ++k) {
    if (fold(s[pos + k]) != static_cast<char32_t>(lit[k])) return false;
  }
  return true;
}

// re.findall(pat, text) as spans.
std::vector<Span> pre_tokenize32(const std::u32string& s) {
  static constexpr std::string_view kLiterals[] = {
      "<|startoftext|>", "<|endoftext|>", "'s", "'t", "'re", "'ve", "'m", "'ll", "'d"};
  std::vector<Span> out;
  const size_t n = s.size();
  size_t pos = 0;
  while (pos < n) {
    const char32_t c = s[pos];
    if (c == U'<' || c == U'\'') {
      bool found = false;
      for (std::string_view lit : kLiterals) {
        if (match_literal(s, pos, lit)) {
          out.push_back({pos, lit.size()});
          pos += lit.size();
          found = true;
          break;
        }
      }
      if (found) continue;
    }
    if (is_letter(c)) {
      size_t e = pos + 1;
      while (e < n && is_letter(s[e])) ++e;
      out.push_back({pos, e - pos});
      pos = e;
    } else if (is_number(c)) {
      out.push_back({pos, 1});
      ++pos;
    } else if (is_symbol(c)) {
      size_t e = pos + 1;
      while (e < n && is_symbol(s[e])) ++e;
      out.push_back({pos, e - pos});
      pos = e;
    } else {
      ++pos;  // whitespace (or U+0345): matched by no alternative
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------- gzip

std::string gunzip(const std::string& bytes, const std::string& label) {
  if (bytes.size() < 2 || static_cast<unsigned char>(bytes[0]) != 0x1F ||
      static_cast<unsigned char>(bytes[1]) != 0x8B) {
    throw_format(label + ": not a gzip file (expected CLIP's bpe_simple_vocab_16e6.txt.gz)");
  }
  z_stream zs{};
  if (inflateInit2(&zs, 16 + MAX_WBITS) != Z_OK)
    throw_internal("CLIP tokenizer: inflateInit2 failed");
  std::string out;
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data()));
  zs.avail_in = static_cast<uInt>(bytes.size());
  char buf[1 << 16];
  for (;;) {
    zs.next_out = reinterpret_cast<Bytef*>(buf);
    zs.avail_out = sizeof(buf);
    const int rc = inflate(&zs, Z_NO_FLUSH);
    out.append(buf, sizeof(buf) - zs.avail_out);
    if (rc == Z_STREAM_END) {
      if (zs.avail_in == 0) break;
      // Another gzip member follows (as Python's gzip reads it).
      if (zs.avail_in < 2 || zs.next_in[0] != 0x1F || zs.next_in[1] != 0x8B) {
        inflateEnd(&zs);
        throw_format(label + ": trailing bytes after the gzip data");
      }
      inflateReset(&zs);
      continue;
    }
    if (rc == Z_OK) continue;
    if (rc == Z_BUF_ERROR && zs.avail_in == 0) {
      inflateEnd(&zs);
      throw_format(label + ": the gzip data is truncated");
    }
    const std::string msg = zs.msg ? zs.msg : "error " + std::to_string(rc);
    inflateEnd(&zs);
    throw_format(label + ": corrupt gzip data (" + msg + ")");
  }
  inflateEnd(&zs);
  return out;
}

}  // namespace

// ---------------------------------------------------------------------------- the tokenizer

struct ClipTokenizer::Impl {
  std::string merges_text;
  std::vector<std::string> pieces;  // id -> vocabulary string (UTF-8)
  int byte_id[256];                 // byte -> the id of its symbol
  int byte_end_id[256];             // byte -> the id of its symbol + "</w>"
  struct Merge {
    int rank;
    int merged;
  };
  std::unordered_map<uint64_t, Merge> merges;  // (left id << 32 | right id) -> merge

  static constexpr size_t kMaxCacheWords = 1 << 16;  // then the cache starts afresh
  mutable std::mutex cache_mutex;
  mutable std::unordered_map<std::string, std::vector<int>> cache;

  const Merge* find_merge(int left, int right) const {
    const auto it = merges.find((static_cast<uint64_t>(left) << 32) | static_cast<uint32_t>(right));
    return it == merges.end() ? nullptr : &it->second;
  }
  std::vector<int> bpe(const std::string& bytes) const;
  std::vector<int> bpe_long(std::vector<int> w) const;
  std::vector<int> bpe_cached(const std::string& bytes) const;
};

// simple_tokenizer.py's bpe(): while a pair of adjacent symbols has a rank, take the lowest-rank
// pair and merge all its occurrences in one left-to-right pass (no overlaps: x x x -> xx x).
// This is quadratic in the word's length; long words take bpe_long, which gives the same result.
std::vector<int> ClipTokenizer::Impl::bpe(const std::string& bytes) const {
  std::vector<int> w;
  w.reserve(bytes.size());
  for (char b : bytes) w.push_back(byte_id[static_cast<unsigned char>(b)]);
  w.back() = byte_end_id[static_cast<unsigned char>(bytes.back())];  // the last carries </w>
  if (w.size() > 48) return bpe_long(std::move(w));
  std::vector<int> next;
  next.reserve(w.size());
  while (w.size() > 1) {
    // The lowest-rank pair present (get_pairs + min by rank).
    int best_rank = INT_MAX, left = -1, right = -1, merged = -1;
    for (size_t i = 0; i + 1 < w.size(); ++i) {
      const Merge* m = find_merge(w[i], w[i + 1]);
      if (m != nullptr && m->rank < best_rank) {
        best_rank = m->rank;
        left = w[i];
        right = w[i + 1];
        merged = m->merged;
      }
    }
    if (merged < 0) break;
    // Merge every occurrence, left to right, without overlaps.
    next.clear();
    for (size_t i = 0; i < w.size();) {
      if (i + 1 < w.size() && w[i] == left && w[i + 1] == right) {
        next.push_back(merged);
        i += 2;
      } else {
        next.push_back(w[i++]);
      }
    }
    w.swap(next);
  }
  return w;
}

// The same merges in O(n log n): the symbols are a linked list and the candidate pairs sit in a
// min-heap by (rank, position). Python merges every occurrence of the lowest-rank pair in one
// pass over the word as it was before that pass, so all heap entries of that rank are taken out
// first and then applied left to right. (A merge never creates a pair of the same rank: that
// would need the merged symbol to equal one of its halves. In a trained file a merge's result
// only pairs at higher ranks anyway; the batches keep other files exact too.) An entry is stale,
// and skipped, when its left symbol or the symbol after it has changed since it was pushed.
// Checked against bpe() on 200 000 random words up to 400 bytes long.
std::vector<int> ClipTokenizer::Impl::bpe_long(std::vector<int> w) const {
  const int n = static_cast<int>(w.size());
  std::vector<int> prev(static_cast<size_t>(n)), next(static_cast<size_t>(n));
  std::vector<char> alive(static_cast<size_t>(n), 1);
  for (int i = 0; i < n; ++i) {
    prev[i] = i - 1;
    next[i] = i + 1 < n ? i + 1 : -1;
  }
  struct Entry {
    int rank, pos, left, right;
    bool operator>(const Entry& o) const { return rank != o.rank ? rank > o.rank : pos > o.pos; }
  };
  std::vector<Entry> heap;
  const auto push = [&](int pos) {
    if (pos < 0 || next[pos] < 0) return;
    const int r = next[pos];
    if (const Merge* m = find_merge(w[pos], w[r])) {
      heap.push_back({m->rank, pos, w[pos], w[r]});
      std::push_heap(heap.begin(), heap.end(), std::greater<Entry>());
    }
  };
  for (int i = 0; i + 1 < n; ++i) push(i);
  std::vector<Entry> batch;
  std::vector<int> touched;
  while (!heap.empty()) {
    const int rank = heap.front().rank;
    batch.clear();
    while (!heap.empty() && heap.front().rank == rank) {
      std::pop_heap(heap.begin(), heap.end(), std::greater<Entry>());
      batch.push_back(heap.back());
      heap.pop_back();
    }
    // Popped in position order (ties on rank are ordered by position).
    touched.clear();
    for (const Entry& e : batch) {
      const int l = e.pos;
      if (!alive[l] || w[l] != e.left) continue;
      const int r = next[l];
      if (r < 0 || w[r] != e.right) continue;
      w[l] = find_merge(e.left, e.right)->merged;
      alive[r] = 0;
      next[l] = next[r];
      if (next[r] >= 0) prev[next[r]] = l;
      touched.push_back(l);
    }
    for (int l : touched) {
      push(prev[l]);
      push(l);
    }
  }
  std::vector<int> out;
  for (int i = 0; i >= 0; i = next[i]) out.push_back(w[i]);
  return out;
}

std::vector<int> ClipTokenizer::Impl::bpe_cached(const std::string& bytes) const {
  {
    std::lock_guard<std::mutex> lock(cache_mutex);
    const auto it = cache.find(bytes);
    if (it != cache.end()) return it->second;
  }
  std::vector<int> ids = bpe(bytes);
  std::lock_guard<std::mutex> lock(cache_mutex);
  if (cache.size() >= kMaxCacheWords) cache.clear();
  cache.emplace(bytes, ids);
  return ids;
}

ClipTokenizer ClipTokenizer::from_gz_file(const std::string& path) {
  return from_merges_text(gunzip(core::read_file(path), path), path);
}

ClipTokenizer ClipTokenizer::from_merges_text(const std::string& text, const std::string& label) {
  auto impl = std::make_shared<Impl>();
  if (const auto bad = core::find_invalid_utf8(text)) {
    const size_t line =
        1 + static_cast<size_t>(std::count(text.begin(), text.begin() + *bad, '\n'));
    throw_format(label + ": line " + std::to_string(line) + ": not valid UTF-8 (at byte " +
                 std::to_string(*bad) + ")");
  }

  // bytes_to_unicode: the printable bytes ! .. ~, ¡ .. ¬, ® .. ÿ stand for themselves, in that
  // order; the other 68 bytes follow, in byte order, as U+0100, U+0101, ...
  char32_t byte_char[256];
  std::vector<int> order;
  for (int b = 0; b < 256; ++b) {
    if ((b >= '!' && b <= '~') || (b >= 0xA1 && b <= 0xAC) || (b >= 0xAE && b <= 0xFF))
      order.push_back(b);
  }
  for (int b = 0; b < 256; ++b) byte_char[b] = static_cast<char32_t>(b);
  int extra = 0;
  for (int b = 0; b < 256; ++b) {
    if (std::find(order.begin(), order.end(), b) == order.end()) {
      order.push_back(b);
      byte_char[b] = static_cast<char32_t>(256 + extra++);
    }
  }
  impl->pieces.reserve(kVocabSize);
  for (int i = 0; i < 256; ++i) {
    std::string p;
    append_utf8(p, byte_char[order[i]]);
    impl->pieces.push_back(p);
  }
  for (int i = 0; i < 256; ++i) impl->pieces.push_back(impl->pieces[i] + "</w>");

  // merges = text.split('\n')[1:48895], each split on whitespace into exactly two symbols.
  std::vector<std::pair<std::string, std::string>> pairs;
  pairs.reserve(kNumMerges);
  size_t pos = text.find('\n');
  for (int line = 2; line <= kNumMerges + 1; ++line) {
    if (pos == std::string::npos) {
      throw_format(label + ": line " + std::to_string(line) + ": the file ends after " +
                   std::to_string(line - 1) + " lines; a CLIP merges file has a version line and " +
                   std::to_string(kNumMerges) + " merges (is it bpe_simple_vocab_16e6.txt?)");
    }
    const size_t begin = pos + 1;
    const size_t end = std::min(text.find('\n', begin), text.size());
    pos = end < text.size() ? end : std::string::npos;
    const std::u32string l = decode_valid_utf8(std::string_view(text).substr(begin, end - begin));
    std::vector<std::u32string> fields;
    for (size_t i = 0; i < l.size();) {
      if (py_isspace(l[i])) {
        ++i;
        continue;
      }
      size_t e = i;
      while (e < l.size() && !py_isspace(l[e])) ++e;
      fields.push_back(l.substr(i, e - i));
      i = e;
    }
    if (fields.size() != 2) {
      throw_format(label + ": line " + std::to_string(line) +
                   ": expected a merge (two symbols separated by a space), got " +
                   quote_for_error(text.substr(begin, end - begin)));
    }
    pairs.emplace_back(to_utf8(fields[0]), to_utf8(fields[1]));
    impl->pieces.push_back(pairs.back().first + pairs.back().second);
  }
  impl->pieces.push_back("<|startoftext|>");
  impl->pieces.push_back("<|endoftext|>");

  // encoder = dict(zip(vocab, ids)) (a repeated string keeps its last id), then
  // bpe_ranks = dict(zip(merges, ranks)) (a repeated pair keeps its last rank). A pair with a
  // symbol that is not in the vocabulary can never occur in a word, so it is left out.
  std::unordered_map<std::string, int> encoder;
  encoder.reserve(impl->pieces.size() * 2);
  for (size_t i = 0; i < impl->pieces.size(); ++i) encoder[impl->pieces[i]] = static_cast<int>(i);
  // A word's first symbols are looked up in the encoder too (ids i and 256 + i for CLIP's file).
  for (int i = 0; i < 256; ++i) {
    impl->byte_id[order[i]] = encoder.at(impl->pieces[i]);
    impl->byte_end_id[order[i]] = encoder.at(impl->pieces[256 + i]);
  }
  impl->merges.reserve(pairs.size() * 2);
  for (size_t r = 0; r < pairs.size(); ++r) {
    const auto a = encoder.find(pairs[r].first);
    const auto b = encoder.find(pairs[r].second);
    if (a == encoder.end() || b == encoder.end()) continue;
    const int merged = encoder.at(pairs[r].first + pairs[r].second);
    impl->merges[(static_cast<uint64_t>(a->second) << 32) | static_cast<uint32_t>(b->second)] =
        Impl::Merge{static_cast<int>(r), merged};
  }
  impl->merges_text = text;
  return ClipTokenizer(std::move(impl));
}

const std::string& ClipTokenizer::merges_text() const {
  return impl_->merges_text;
}

std::string ClipTokenizer::clean_text(const std::string& utf8) {
  return to_utf8(clean32(decode_text(utf8)));
}

std::vector<std::string> ClipTokenizer::pre_tokenize(const std::string& cleaned_utf8) {
  const std::u32string s = decode_text(cleaned_utf8);
  std::vector<std::string> out;
  for (const Span& sp : pre_tokenize32(s)) out.push_back(to_utf8(s.data() + sp.begin, sp.length));
  return out;
}

std::vector<int> ClipTokenizer::encode(const std::string& utf8) const {
  const std::u32string s = clean32(decode_text(utf8));
  std::vector<int> ids;
  for (const Span& sp : pre_tokenize32(s)) {
    const std::string bytes = to_utf8(s.data() + sp.begin, sp.length);
    if (bytes == "<|startoftext|>") {
      ids.push_back(kSotToken);
    } else if (bytes == "<|endoftext|>") {
      ids.push_back(kEotToken);
    } else {
      const std::vector<int> word = impl_->bpe_cached(bytes);
      ids.insert(ids.end(), word.begin(), word.end());
    }
  }
  return ids;
}

std::vector<int64_t> ClipTokenizer::tokenize(const std::string& utf8, int context_length) const {
  if (context_length < 1) {
    throw_invalid("CLIP tokenizer: context_length must be at least 1, got " +
                  std::to_string(context_length));
  }
  const std::vector<int> bpe = encode(utf8);
  std::vector<int64_t> out(static_cast<size_t>(context_length), 0);
  out[0] = kSotToken;
  const size_t cl = out.size();
  const size_t n = std::min(bpe.size(), cl - 1);
  for (size_t i = 0; i < n; ++i) out[1 + i] = bpe[i];
  // [sot] + bpe + [eot]: when that is longer than context_length, the last kept id becomes eot.
  out[std::min(1 + bpe.size(), cl - 1)] = kEotToken;
  return out;
}

std::string ClipTokenizer::piece(int id) const {
  if (id < 0 || id >= static_cast<int>(impl_->pieces.size())) {
    throw_invalid("CLIP tokenizer: token id " + std::to_string(id) + " is out of range [0, " +
                  std::to_string(impl_->pieces.size()) + ")");
  }
  return impl_->pieces[static_cast<size_t>(id)];
}

size_t ClipTokenizer::cache_size() const {
  std::lock_guard<std::mutex> lock(impl_->cache_mutex);
  return impl_->cache.size();
}

void ClipTokenizer::clear_cache() const {
  std::lock_guard<std::mutex> lock(impl_->cache_mutex);
  impl_->cache.clear();
}

std::string html_unescape(const std::string& utf8) {
  return to_utf8(html_unescape32(decode_text(utf8)));
}

int clip_eot_index(const std::vector<int64_t>& tokens) {
  if (tokens.empty()) throw_invalid("clip_eot_index: no tokens");
  return static_cast<int>(std::max_element(tokens.begin(), tokens.end()) - tokens.begin());
}

}  // namespace stmc::text
