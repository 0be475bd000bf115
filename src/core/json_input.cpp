#include "core/json_input.h"

#include <utility>
#include <vector>

namespace stmc::core {

namespace {

using Json = nlohmann::json;

// Builds the document like nlohmann's own DOM parser, refusing duplicate keys and deep nesting
// (with the JSON path) and keeping the first syntax error (with its byte).
class Builder : public nlohmann::json_sax<Json> {
 public:
  Builder(Json& root, int max_depth) : root_(root), max_depth_(max_depth) {}
  std::optional<JsonInputError> error;

  bool null() override { return put(Json(nullptr)); }
  bool boolean(bool v) override { return put(Json(v)); }
  bool number_integer(number_integer_t v) override { return put(Json(v)); }
  bool number_unsigned(number_unsigned_t v) override { return put(Json(v)); }
  bool number_float(number_float_t v, const string_t&) override { return put(Json(v)); }
  bool string(string_t& v) override { return put(Json(std::move(v))); }
  bool binary(binary_t& v) override { return put(Json::binary(std::move(v))); }
  bool start_object(std::size_t) override { return open(Json::object(), true); }
  bool start_array(std::size_t) override { return open(Json::array(), false); }
  bool end_object() override { return close(); }
  bool end_array() override { return close(); }
  bool key(string_t& k) override {
    Frame& f = frames_.back();
    Json& obj = *stack_.back();
    if (obj.contains(k)) {
      fail_at_path("duplicate key \"" + excerpt(k, 60) + "\" (each key may appear once)",
                   path(true));
      return false;
    }
    f.key = k;
    slot_ = &obj[k];
    return true;
  }
  bool parse_error(std::size_t position, const std::string&,
                   const nlohmann::detail::exception& ex) override {
    if (error) return false;
    JsonInputError e;
    e.byte = position > 0 ? position - 1 : 0;
    std::string what = ex.what();
    // "[json.exception.parse_error.101] parse error at line 1, column 5: syntax error ..." and
    // "[json.exception.out_of_range.406] number overflow parsing '1e400'": the part after.
    const size_t col = what.find("column ");
    size_t cut = col != std::string::npos ? what.find(": ", col) : std::string::npos;
    if (cut != std::string::npos) {
      what = what.substr(cut + 2);
    } else if ((cut = what.find("] ")) != std::string::npos) {
      what = what.substr(cut + 2);
    }
    if (what.rfind("number overflow", 0) == 0) what += " (it does not fit a double)";
    e.message = excerpt(what, 240);
    error = std::move(e);
    return false;
  }

 private:
  struct Frame {
    bool object = false;
    size_t index = 0;  // arrays: the next element's index
    std::string key;   // objects: the current key
  };

  // The path of the value being read; without its key when `container` (the object's own path).
  std::string path(bool container = false) const {
    std::string p;
    for (size_t i = 0; i < frames_.size(); ++i) {
      const Frame& f = frames_[i];
      if (f.object) {
        if (container && i + 1 == frames_.size()) break;
        p += (p.empty() ? "" : ".") + excerpt(f.key, 60);
      } else {
        p += "[" + std::to_string(f.index) + "]";
      }
    }
    return p;
  }
  void fail_at_path(std::string message, std::string where) {
    if (error) return;
    JsonInputError e;
    e.path = std::move(where);
    e.message = std::move(message);
    error = std::move(e);
  }
  Json* place(Json&& v) {
    if (stack_.empty()) {
      root_ = std::move(v);
      return &root_;
    }
    Json& top = *stack_.back();
    if (top.is_array()) {
      top.push_back(std::move(v));
      ++frames_.back().index;
      return &top.back();
    }
    *slot_ = std::move(v);
    return slot_;
  }
  bool put(Json&& v) {
    place(std::move(v));
    return true;
  }
  bool open(Json&& v, bool object) {
    if (static_cast<int>(stack_.size()) >= max_depth_) {
      std::string where = path();
      if (!frames_.empty() && !frames_.back().object)
        where += "[" + std::to_string(frames_.back().index) + "]";
      fail_at_path("nesting deeper than " + std::to_string(max_depth_) + " levels", where);
      return false;
    }
    // Path bookkeeping: an array's element index is taken before it is placed.
    Json* p = place(std::move(v));
    if (!frames_.empty() && !frames_.back().object) --frames_.back().index;
    stack_.push_back(p);
    frames_.push_back(Frame{object, 0, {}});
    return true;
  }
  bool close() {
    stack_.pop_back();
    frames_.pop_back();
    if (!frames_.empty() && !frames_.back().object) ++frames_.back().index;
    return true;
  }

  Json& root_;
  int max_depth_;
  std::vector<Json*> stack_;
  std::vector<Frame> frames_;
  Json* slot_ = nullptr;
};

}  // namespace

std::optional<JsonInputError> parse_json_input(std::string_view text, Json& out, int max_depth) {
  out = Json();
  Builder b(out, max_depth);
  const bool ok = Json::sax_parse(text.begin(), text.end(), &b);
  if (b.error) return b.error;
  if (!ok) return JsonInputError{0, "", "not valid JSON"};
  return std::nullopt;
}

std::string describe(const JsonInputError& e) {
  if (e.byte != std::string::npos) return "byte " + std::to_string(e.byte + 1) + ": " + e.message;
  return e.path.empty() ? e.message : e.path + ": " + e.message;
}

std::string excerpt(std::string_view s, size_t max_bytes) {
  if (s.size() <= max_bytes) return std::string(s);
  size_t n = max_bytes;
  while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xC0) == 0x80) --n;  // a UTF-8 boundary
  return std::string(s.substr(0, n)) + "... (" + std::to_string(s.size()) + " bytes)";
}

std::string bounded_message(const std::string& message, size_t max_bytes) {
  if (message.size() <= max_bytes) return message;
  const size_t tail = max_bytes / 4;
  size_t head = max_bytes - tail;
  while (head > 0 && (static_cast<unsigned char>(message[head]) & 0xC0) == 0x80) --head;
  size_t from = message.size() - tail;
  while (from < message.size() && (static_cast<unsigned char>(message[from]) & 0xC0) == 0x80)
    ++from;
  return message.substr(0, head) + " [... " + std::to_string(from - head) + " bytes cut ...] " +
         message.substr(from);
}

}  // namespace stmc::core
