#include "io/bvh_reader.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "core/file_util.h"
#include "core/json_input.h"
#include "stmc/error.h"

namespace stmc::io {

namespace {

constexpr double kDegToRad = M_PI / 180.0;

struct Token {
  std::string text;
  int line;
};

// Splits on spaces, tabs, CR and LF, keeping each token's 1-based line. '{' and '}' are
// separate tokens even when glued to a word.
std::vector<Token> tokenize(const std::string& s) {
  std::vector<Token> out;
  int line = 1;
  std::string cur;
  int cur_line = 1;
  auto flush = [&] {
    if (!cur.empty()) out.push_back({cur, cur_line});
    cur.clear();
  };
  for (size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '\n' || (c == '\r' && (i + 1 >= s.size() || s[i + 1] != '\n'))) {
      flush();
      ++line;
    } else if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v') {
      flush();
    } else if (c == '{' || c == '}') {
      flush();
      out.push_back({std::string(1, c), line});
    } else {
      if (cur.empty()) cur_line = line;
      cur += c;
    }
  }
  flush();
  return out;
}

bool iequals(const std::string& a, const char* b) {
  size_t i = 0;
  for (; i < a.size() && b[i] != '\0'; ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) !=
        std::tolower(static_cast<unsigned char>(b[i])))
      return false;
  return i == a.size() && b[i] == '\0';
}

class Parser {
 public:
  Parser(const std::string& text, std::string label)
      : tokens_(tokenize(text)), label_(std::move(label)) {}

  Bvh parse() {
    Bvh bvh;
    expect_keyword("HIERARCHY");
    if (!at_end() && iequals(peek().text, "ROOT")) {
      parse_node(bvh, -1);
    } else {
      fail(at_end() ? last_line() : peek().line, "expected 'ROOT' after HIERARCHY");
    }
    if (!at_end() && iequals(peek().text, "ROOT"))
      fail(peek().line, "a second ROOT: only one skeleton per file is supported");
    expect_keyword("MOTION");
    parse_motion(bvh);
    return bvh;
  }

 private:
  [[noreturn]] void fail(int line, const std::string& what) const {
    throw_format(label_ + ":" + std::to_string(line) + ": BVH: " + what);
  }
  bool at_end() const { return pos_ >= tokens_.size(); }
  const Token& peek() const { return tokens_[pos_]; }
  int last_line() const { return tokens_.empty() ? 1 : tokens_.back().line; }
  const Token& next(const char* what) {
    if (at_end()) fail(last_line(), std::string("unexpected end of file, expected ") + what);
    return tokens_[pos_++];
  }
  void expect_keyword(const char* kw) {
    const Token& t = next(kw);
    if (!iequals(t.text, kw))
      fail(t.line, std::string("expected '") + kw + "', found '" + core::excerpt(t.text) + "'");
  }
  double number(const char* what) {
    const Token& t = next(what);
    return to_number(t, what);
  }
  double to_number(const Token& t, const char* what) const {
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(t.text.c_str(), &end);
    if (end != t.text.c_str() + t.text.size() || t.text.empty() || errno == ERANGE ||
        !std::isfinite(v))
      fail(t.line, std::string("expected a number for ") + what + ", found '" +
                       core::excerpt(t.text) + "'");
    return v;
  }

  // ROOT/JOINT name { OFFSET x y z CHANNELS n ... (JOINT|End Site)* }
  void parse_node(Bvh& bvh, int parent, int depth = 1) {
    const Token& kw = next("ROOT/JOINT");
    if (depth > kMaxBvhDepth)
      fail(kw.line, "joints nested deeper than " + std::to_string(kMaxBvhDepth) + " levels");
    BvhNode node;
    node.parent = parent;
    node.line = kw.line;
    const bool end_site = iequals(kw.text, "End");
    if (end_site) {
      const Token& site = next("'Site'");
      if (!iequals(site.text, "Site"))
        fail(site.line, "expected 'End Site', found 'End " + core::excerpt(site.text) + "'");
      node.end_site = true;
    }
    // The name: the rest of the keyword's line (names may contain spaces).
    std::string name;
    while (!at_end() && peek().line == kw.line && peek().text != "{") {
      if (!name.empty()) name += ' ';
      name += tokens_[pos_++].text;
    }
    if (end_site) {
      node.name = name.empty() ? bvh.nodes[parent].name + "_end" : name;
    } else {
      if (name.empty())
        fail(kw.line, "joint without a name after '" + core::excerpt(kw.text) + "'");
      node.name = name;
    }
    if (static_cast<int>(bvh.nodes.size()) >= kMaxBvhNodes)
      fail(kw.line, "more than " + std::to_string(kMaxBvhNodes) + " joints");
    const Token& open = next("'{'");
    if (open.text != "{")
      fail(open.line, "expected '{' after '" + core::excerpt(node.name) + "', found '" +
                          core::excerpt(open.text) + "'");
    const Token& off = next("OFFSET");
    if (!iequals(off.text, "OFFSET"))
      fail(off.line, "expected 'OFFSET' in '" + core::excerpt(node.name) + "', found '" +
                         core::excerpt(off.text) + "'");
    for (int c = 0; c < 3; ++c) node.offset[c] = number("OFFSET");
    if (!end_site) {
      const Token& ch = next("CHANNELS");
      if (!iequals(ch.text, "CHANNELS"))
        fail(ch.line, "expected 'CHANNELS' in '" + core::excerpt(node.name) + "', found '" +
                          core::excerpt(ch.text) + "'");
      const Token& nt = next("a channel count");
      const double n = to_number(nt, "the channel count");
      if (n != std::floor(n) || n < 0 || n > 6)
        fail(nt.line, "channel count must be 0 to 6, found '" + core::excerpt(nt.text) + "'");
      bool seen[6] = {};
      for (int i = 0; i < static_cast<int>(n); ++i) {
        const Token& c = next("a channel name");
        BvhChannel k;
        if (!channel_from_name(c.text, &k))
          fail(c.line, "unknown channel '" + core::excerpt(c.text) +
                           "' (expected X/Y/Z position/rotation)");
        if (seen[static_cast<int>(k)])
          fail(c.line, "channel '" + core::excerpt(c.text) + "' listed twice");
        seen[static_cast<int>(k)] = true;
        node.channels.push_back(k);
      }
      node.first_channel = bvh.n_channels;
      bvh.n_channels += static_cast<int>(node.channels.size());
    }
    const int index = static_cast<int>(bvh.nodes.size());
    bvh.nodes.push_back(node);
    for (;;) {
      if (at_end())
        fail(last_line(),
             "unexpected end of file inside '" + core::excerpt(node.name) + "' (missing '}')");
      const Token& t = peek();
      if (t.text == "}") {
        ++pos_;
        break;
      }
      if (end_site)
        fail(t.line, "an End Site holds only an OFFSET, found '" + core::excerpt(t.text) + "'");
      if (iequals(t.text, "JOINT") || iequals(t.text, "End")) {
        parse_node(bvh, index, depth + 1);
      } else {
        fail(t.line, "expected 'JOINT', 'End Site' or '}' in '" + core::excerpt(node.name) +
                         "', found '" + core::excerpt(t.text) + "'");
      }
    }
  }

  static bool channel_from_name(const std::string& s, BvhChannel* out) {
    static const char* names[6] = {"Xposition", "Yposition", "Zposition",
                                   "Xrotation", "Yrotation", "Zrotation"};
    for (int i = 0; i < 6; ++i)
      if (iequals(s, names[i])) {
        *out = static_cast<BvhChannel>(i);
        return true;
      }
    return false;
  }

  void parse_motion(Bvh& bvh) {
    // "Frames: N" (also "Frames:N") and "Frame Time: t".
    const Token& f = next("'Frames:'");
    std::string count;
    if (iequals(f.text, "Frames:")) {
      count = next("the frame count").text;
    } else if (f.text.size() > 7 && iequals(f.text.substr(0, 7), "Frames:")) {
      count = f.text.substr(7);
    } else {
      fail(f.line, "expected 'Frames:', found '" + core::excerpt(f.text) + "'");
    }
    const double n = to_number({count, f.line}, "Frames");
    if (n != std::floor(n) || n < 0) fail(f.line, "bad frame count '" + core::excerpt(count) + "'");
    if (n > kMaxBvhFrames)
      fail(f.line, "frame count " + core::excerpt(count) + " is more than the " +
                       std::to_string(kMaxBvhFrames) + " allowed");
    // Every frame is one pose of every joint in memory, whatever the channels hold (a
    // skeleton with no channels holds no values for its frames).
    if (n * static_cast<double>(bvh.nodes.size()) > kMaxBvhFrameJoints)
      fail(f.line, "frame count " + core::excerpt(count) + " for " +
                       std::to_string(bvh.nodes.size()) + " joints is more than the " +
                       std::to_string(static_cast<long long>(kMaxBvhFrameJoints)) +
                       " joint poses allowed");
    if (bvh.n_channels == 0 && n > 1)
      fail(f.line, "the skeleton has no channels (CHANNELS 0 everywhere), so its " +
                       core::excerpt(count) + " frames hold no motion");
    bvh.n_frames = static_cast<int>(n);
    const Token& ft = next("'Frame Time:'");
    if (!iequals(ft.text, "Frame"))
      fail(ft.line, "expected 'Frame Time:', found '" + core::excerpt(ft.text) + "'");
    const Token& tt = next("'Time:'");
    std::string value;
    if (iequals(tt.text, "Time:")) {
      value = next("the frame time").text;
    } else if (tt.text.size() > 5 && iequals(tt.text.substr(0, 5), "Time:")) {
      value = tt.text.substr(5);
    } else {
      fail(tt.line, "expected 'Frame Time:', found 'Frame " + core::excerpt(tt.text) + "'");
    }
    bvh.frame_time = to_number({value, tt.line}, "Frame Time");
    if (!(bvh.frame_time > 0))
      fail(tt.line, "Frame Time must be positive, found '" + core::excerpt(value) + "'");

    const size_t expected = static_cast<size_t>(bvh.n_frames) * bvh.n_channels;
    const size_t available = tokens_.size() - pos_;
    if (available < expected) {
      const int complete = bvh.n_channels > 0 ? static_cast<int>(available / bvh.n_channels) : 0;
      fail(last_line(), "file declares " + std::to_string(bvh.n_frames) + " frames of " +
                            std::to_string(bvh.n_channels) + " channels but holds only " +
                            std::to_string(available) + " values (" + std::to_string(complete) +
                            " complete frames); the file may be truncated");
    }
    if (available > expected)
      fail(tokens_[pos_ + expected].line, "more values than the declared " +
                                              std::to_string(bvh.n_frames) + " frames of " +
                                              std::to_string(bvh.n_channels) + " channels");
    bvh.frames.resize(expected);
    for (size_t i = 0; i < expected; ++i) {
      const Token& t = tokens_[pos_ + i];
      bvh.frames[i] = to_number(t, "a channel value");
    }
    pos_ += expected;
  }

  std::vector<Token> tokens_;
  std::string label_;
  size_t pos_ = 0;
};

motion::Mat3 axis_rotation(BvhChannel c, double degrees) {
  const double a = degrees * kDegToRad;
  switch (c) {
    case BvhChannel::kXrotation:
      return motion::rot_x(a);
    case BvhChannel::kYrotation:
      return motion::rot_y(a);
    default:
      return motion::rot_z(a);
  }
}

}  // namespace

int Bvh::find(const std::string& name) const {
  for (size_t i = 0; i < nodes.size(); ++i)
    if (nodes[i].name == name) return static_cast<int>(i);
  return -1;
}

Bvh parse_bvh(const std::string& text, const std::string& label) {
  return Parser(text, label).parse();
}

Bvh load_bvh(const std::string& path) {
  return parse_bvh(core::read_file(path, kMaxBvhFileBytes, "a BVH file"), path);
}

BvhLocalTransform bvh_local_transform(const Bvh& bvh, int node, int frame) {
  const BvhNode& n = bvh.nodes[node];
  BvhLocalTransform out;
  out.translation = n.offset;
  for (size_t i = 0; i < n.channels.size(); ++i) {
    const BvhChannel c = n.channels[i];
    const double v = bvh.value(frame, n.first_channel + static_cast<int>(i));
    if (c <= BvhChannel::kZposition) {
      out.translation[static_cast<int>(c)] = v;
    } else {
      out.rotation = out.rotation * axis_rotation(c, v);
    }
  }
  return out;
}

std::vector<motion::Mat3> bvh_world_rotations(const Bvh& bvh, int frame) {
  std::vector<motion::Mat3> w(bvh.nodes.size());
  for (size_t j = 0; j < bvh.nodes.size(); ++j) {
    const int p = bvh.nodes[j].parent;
    const auto local = bvh_local_transform(bvh, static_cast<int>(j), frame);
    w[j] = p < 0 ? local.rotation : w[p] * local.rotation;
  }
  return w;
}

std::vector<double> bvh_world_positions(const Bvh& bvh) {
  const size_t n = bvh.nodes.size();
  std::vector<double> out(static_cast<size_t>(bvh.n_frames) * n * 3);
  std::vector<motion::Mat3> w(n);
  for (int f = 0; f < bvh.n_frames; ++f) {
    double* p = &out[static_cast<size_t>(f) * n * 3];
    for (size_t j = 0; j < n; ++j) {
      const int par = bvh.nodes[j].parent;
      const auto local = bvh_local_transform(bvh, static_cast<int>(j), f);
      if (par < 0) {
        w[j] = local.rotation;
        for (int c = 0; c < 3; ++c) p[3 * j + c] = local.translation[c];
      } else {
        w[j] = w[par] * local.rotation;
        const motion::Vec3 d = w[par] * local.translation;
        for (int c = 0; c < 3; ++c) p[3 * j + c] = p[3 * par + c] + d[c];
      }
    }
  }
  return out;
}

}  // namespace stmc::io
