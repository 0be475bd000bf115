#include "text/word_vectors.h"

#include <lzma.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "core/file_util.h"
#include "io/safetensors.h"
#include "stmc/error.h"

namespace stmc::text {
namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() > suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string drop(const std::string& s, size_t n) {
  return s.substr(0, s.size() - n);
}

// Candidate spellings of an OOV token, in the order of word_vectors.h.
std::vector<std::string> normalisations(const std::string& w) {
  std::vector<std::string> c;
  if (ends_with(w, "'s")) c.push_back(drop(w, 2));
  if (ends_with(w, "s'")) c.push_back(drop(w, 1));
  const std::string base = c.empty() ? w : c.back();
  if (ends_with(base, "ies")) c.push_back(drop(base, 3) + "y");
  if (ends_with(base, "es")) c.push_back(drop(base, 2));
  if (ends_with(base, "s") && !ends_with(base, "ss")) c.push_back(drop(base, 1));
  for (const char* suf : {"ing", "ed"}) {
    const size_t n = std::strlen(suf);
    if (!ends_with(base, suf) || base.size() < n + 2) continue;
    const std::string stem = drop(base, n);
    c.push_back(stem);
    c.push_back(stem + "e");
    if (stem.size() >= 2 && stem.back() == stem[stem.size() - 2]) c.push_back(drop(stem, 1));
  }
  if (ends_with(base, "our")) c.push_back(drop(base, 3) + "or");
  if (ends_with(base, "ise")) c.push_back(drop(base, 3) + "ize");
  if (w == "a") c.emplace_back("an");
  if (w == "i") c.emplace_back("me");
  return c;
}

}  // namespace

std::string read_maybe_xz(const std::string& path) {
  const std::string raw = core::read_file(path);
  if (!ends_with(path, ".xz")) return raw;
  lzma_stream strm = LZMA_STREAM_INIT;
  if (lzma_stream_decoder(&strm, UINT64_MAX, LZMA_CONCATENATED) != LZMA_OK)
    throw_internal("liblzma: cannot start a decoder");
  std::string out;
  std::string buf(1 << 20, '\0');
  strm.next_in = reinterpret_cast<const uint8_t*>(raw.data());
  strm.avail_in = raw.size();
  lzma_ret ret = LZMA_OK;
  while (ret == LZMA_OK) {
    strm.next_out = reinterpret_cast<uint8_t*>(&buf[0]);
    strm.avail_out = buf.size();
    ret = lzma_code(&strm, LZMA_FINISH);
    out.append(buf.data(), buf.size() - strm.avail_out);
  }
  lzma_end(&strm);
  if (ret != LZMA_STREAM_END)
    throw_format(path + ": not a valid .xz file (liblzma error " + std::to_string(ret) + ")");
  return out;
}

WordVectors::WordVectors(std::vector<std::string> words, std::vector<float> vectors, int dim)
    : words_(std::move(words)), vectors_(std::move(vectors)), dim_(dim) {
  if (dim_ <= 0 || vectors_.size() != words_.size() * static_cast<size_t>(dim_))
    throw_invalid("WordVectors: vectors must be [N, dim] for N words");
  build_index("<memory>");
}

void WordVectors::build_index(const std::string& label) {
  index_.clear();
  index_.reserve(words_.size());
  for (size_t i = 0; i < words_.size(); ++i)
    if (!index_.emplace(words_[i], static_cast<int>(i)).second)
      throw_format(label + ": duplicate word '" + words_[i] + "' (line " + std::to_string(i + 1) +
                   ")");
}

WordVectors WordVectors::load(const std::string& path) {
  return parse(read_maybe_xz(path), path);
}

WordVectors WordVectors::parse(const std::string& text, const std::string& label) {
  WordVectors wv;
  size_t pos = 0;
  int line_no = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const size_t sp = line.find(' ');
    const std::string where = label + ":" + std::to_string(line_no);
    if (sp == std::string::npos || sp == 0) throw_format(where + ": expected 'word v1 v2 ...'");
    wv.words_.push_back(line.substr(0, sp));
    const char* p = line.c_str() + sp;
    int n = 0;
    while (true) {
      while (*p == ' ') ++p;
      if (*p == '\0') break;
      char* q = nullptr;
      errno = 0;
      const float v = std::strtof(p, &q);
      if (q == p || errno == ERANGE || (*q != ' ' && *q != '\0'))
        throw_format(where + ": value " + std::to_string(n + 1) + " is not a number");
      wv.vectors_.push_back(v);
      ++n;
      p = q;
    }
    if (wv.dim_ == 0) wv.dim_ = n;
    if (n != wv.dim_ || n == 0)
      throw_format(where + ": " + std::to_string(n) + " values, expected " +
                   std::to_string(wv.dim_));
  }
  if (wv.words_.empty()) throw_format(label + ": no word vectors");
  wv.build_index(label);
  return wv;
}

int WordVectors::find(const std::string& word) const {
  auto it = index_.find(word);
  return it == index_.end() ? kUnknownToken : it->second;
}

int WordVectors::lookup(const std::string& token) const {
  const int id = find(token);
  if (id != kUnknownToken) return id;
  for (const auto& c : normalisations(token)) {
    const int n = find(c);
    if (n != kUnknownToken) return n;
  }
  return kUnknownToken;
}

WordVectors WordVectors::subset(const std::vector<std::string>& keep) const {
  std::vector<std::string> words;
  std::vector<float> vecs;
  std::unordered_map<std::string, int> seen;
  for (const auto& w : keep) {
    const int id = lookup(w);
    if (id == kUnknownToken || seen.count(words_[id])) continue;
    seen.emplace(words_[id], 1);
    words.push_back(words_[id]);
    vecs.insert(vecs.end(), vector(id), vector(id) + dim_);
  }
  if (words.empty()) throw_invalid("WordVectors::subset: none of the words is known");
  return WordVectors(std::move(words), std::move(vecs), dim_);
}

std::vector<std::string> WordVectors::first_words(int n) const {
  const size_t k = std::min(words_.size(), static_cast<size_t>(std::max(0, n)));
  return std::vector<std::string>(words_.begin(), words_.begin() + static_cast<long>(k));
}

void WordVectors::add_to(io::SafeTensors* st, const std::string& prefix) const {
  std::string joined;
  for (size_t i = 0; i < words_.size(); ++i) joined += (i ? "\n" : "") + words_[i];
  const std::vector<uint8_t> bytes(joined.begin(), joined.end());
  st->add(prefix + ".words", io::TensorData::from_u8({static_cast<int64_t>(bytes.size())}, bytes));
  st->add(prefix + ".vectors",
          io::TensorData::from_f32({static_cast<int64_t>(words_.size()), dim_}, vectors_));
}

WordVectors WordVectors::from(const io::SafeTensors& st, const std::string& prefix) {
  const auto& w = st.get(prefix + ".words");
  const auto& v = st.get(prefix + ".vectors");
  if (w.dtype != io::DType::kU8 || v.shape.size() != 2)
    throw_format("tensor '" + prefix + ".words' must be U8 and '" + prefix + ".vectors' [N, dim]");
  WordVectors wv;
  std::string cur;
  for (char c : w.bytes) {
    if (c == '\n') {
      wv.words_.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  wv.words_.push_back(cur);
  wv.dim_ = static_cast<int>(v.shape[1]);
  wv.vectors_ = v.to_f32();
  if (static_cast<int64_t>(wv.words_.size()) != v.shape[0])
    throw_format("tensor '" + prefix + ".vectors' has " + std::to_string(v.shape[0]) +
                 " rows for " + std::to_string(wv.words_.size()) + " words");
  wv.build_index(prefix + ".words");
  return wv;
}

}  // namespace stmc::text
