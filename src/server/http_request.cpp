#include "server/http_request.h"

#include <cctype>

namespace stmc::server {

namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

bool is_token_char(char c) {
  const auto u = static_cast<unsigned char>(c);
  if (std::isalnum(u)) return true;
  for (const char* p = "!#$%&'*+-.^_`|~"; *p; ++p)
    if (*p == c) return true;
  return false;
}

HttpParse error(int status, std::string message) {
  HttpParse p;
  p.state = HttpParse::State::kError;
  p.status = status;
  p.message = std::move(message);
  return p;
}

int hex(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

const std::string* HttpRequestHead::header(const std::string& lower_name) const {
  for (const auto& [k, v] : headers)
    if (k == lower_name) return &v;
  return nullptr;
}

std::optional<std::string> percent_decode(std::string_view s, bool plus_is_space) {
  std::string out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%') {
      if (i + 2 >= s.size()) return std::nullopt;
      const int a = hex(s[i + 1]);
      const int b = hex(s[i + 2]);
      if (a < 0 || b < 0) return std::nullopt;
      out += static_cast<char>(a * 16 + b);
      i += 2;
    } else if (plus_is_space && s[i] == '+') {
      out += ' ';
    } else {
      out += s[i];
    }
  }
  return out;
}

HttpParse parse_http_head(std::string_view in, const HttpLimits& limits) {
  // The blank line that ends the head: CRLF CRLF (a bare LF is accepted, as most servers do).
  size_t end = std::string_view::npos, body = 0;
  for (size_t i = 0; i < in.size() && i < limits.max_header_bytes + 4; ++i) {
    if (in[i] != '\n') continue;
    if (i + 1 < in.size() && in[i + 1] == '\n') {
      end = i;
      body = i + 2;
      break;
    }
    if (i + 2 < in.size() && in[i + 1] == '\r' && in[i + 2] == '\n') {
      end = i;
      body = i + 3;
      break;
    }
  }
  if (end == std::string_view::npos) {
    if (in.size() > limits.max_header_bytes)
      return error(431, "the request head is larger than " +
                            std::to_string(limits.max_header_bytes) + " bytes");
    return HttpParse{};
  }
  if (body > limits.max_header_bytes + 4)
    return error(431, "the request head is larger than " + std::to_string(limits.max_header_bytes) +
                          " bytes");

  HttpParse out;
  HttpRequestHead& h = out.head;
  h.head_bytes = body;
  // Lines of the head, each without its CR LF.
  std::vector<std::string_view> lines;
  {
    size_t a = 0;
    const std::string_view head = in.substr(0, end + 1);
    while (a < head.size()) {
      size_t e = head.find('\n', a);
      if (e == std::string_view::npos) e = head.size();
      std::string_view l = head.substr(a, e - a);
      if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
      lines.push_back(l);
      a = e + 1;
    }
  }
  // Leading empty lines before a request line are tolerated (RFC 9112 2.2).
  size_t first = 0;
  while (first < lines.size() && lines[first].empty()) ++first;
  if (first >= lines.size()) return error(400, "no request line");
  const std::string_view rl = lines[first];
  const size_t sp1 = rl.find(' ');
  const size_t sp2 = sp1 == std::string_view::npos ? sp1 : rl.find(' ', sp1 + 1);
  if (sp1 == std::string_view::npos || sp2 == std::string_view::npos ||
      rl.find(' ', sp2 + 1) != std::string_view::npos)
    return error(400, "malformed request line (expected METHOD TARGET HTTP/1.1)");
  const std::string_view method = rl.substr(0, sp1);
  const std::string_view target = rl.substr(sp1 + 1, sp2 - sp1 - 1);
  const std::string_view version = rl.substr(sp2 + 1);
  if (method.empty() || method.size() > 16) return error(400, "malformed method");
  for (char c : method)
    if (!is_token_char(c)) return error(400, "malformed method");
  if (version.size() != 8 || version.substr(0, 7) != "HTTP/1." || version[7] < '0' ||
      version[7] > '9')
    return error(505, "only HTTP/1.x is supported");
  h.minor_version = version[7] - '0';
  h.keep_alive = h.minor_version >= 1;
  if (target.size() > limits.max_target_bytes)
    return error(414, "the request target is longer than " +
                          std::to_string(limits.max_target_bytes) + " bytes");
  if (target.empty() || target[0] != '/')
    return error(400, "the request target must be a path starting with '/'");
  for (char c : target)
    if (static_cast<unsigned char>(c) <= 0x20 || c == 0x7f)
      return error(400, "the request target contains a control character");
  h.method = std::string(method);
  h.target = std::string(target);
  const size_t q = target.find('?');
  const std::string_view raw_path = target.substr(0, q);
  auto path = percent_decode(raw_path, false);
  if (!path) return error(400, "malformed percent-escape in the path");
  h.path = std::move(*path);
  if (q != std::string_view::npos) {
    std::string_view qs = target.substr(q + 1);
    const size_t hash = qs.find('#');
    if (hash != std::string_view::npos) qs = qs.substr(0, hash);
    size_t a = 0;
    while (a <= qs.size()) {
      size_t e = qs.find('&', a);
      if (e == std::string_view::npos) e = qs.size();
      const std::string_view part = qs.substr(a, e - a);
      if (!part.empty()) {
        const size_t eq = part.find('=');
        auto k = percent_decode(part.substr(0, eq), true);
        auto v = percent_decode(
            eq == std::string_view::npos ? std::string_view() : part.substr(eq + 1), true);
        if (!k || !v) return error(400, "malformed percent-escape in the query");
        h.query.emplace(std::move(*k), std::move(*v));
      }
      a = e + 1;
    }
  }

  bool have_length = false;
  for (size_t i = first + 1; i < lines.size(); ++i) {
    const std::string_view l = lines[i];
    if (l.empty()) continue;
    if (l[0] == ' ' || l[0] == '\t') return error(400, "obsolete header line folding");
    const size_t colon = l.find(':');
    if (colon == std::string_view::npos || colon == 0)
      return error(400, "malformed header line (expected Name: value)");
    const std::string_view name = l.substr(0, colon);
    for (char c : name)
      if (!is_token_char(c)) return error(400, "malformed header name");
    const std::string_view value = trim(l.substr(colon + 1));
    for (char c : value)
      if ((static_cast<unsigned char>(c) < 0x20 && c != '\t') || c == 0x7f)
        return error(400, "a header value contains a control character");
    if (h.headers.size() >= limits.max_header_count)
      return error(431, "more than " + std::to_string(limits.max_header_count) + " headers");
    h.headers.emplace_back(lower(name), std::string(value));
    const std::string& key = h.headers.back().first;
    const std::string& val = h.headers.back().second;
    if (key == "content-length") {
      if (val.empty() || val.size() > 18) return error(400, "malformed Content-Length");
      size_t n = 0;
      for (char c : val) {
        if (c < '0' || c > '9') return error(400, "malformed Content-Length");
        n = n * 10 + static_cast<size_t>(c - '0');
      }
      if (have_length && n != h.content_length)
        return error(400, "conflicting Content-Length headers");
      have_length = true;
      h.content_length = n;
    } else if (key == "transfer-encoding") {
      return error(501,
                   "Transfer-Encoding (chunked bodies) is not supported; send "
                   "Content-Length");
    } else if (key == "connection") {
      const std::string v = lower(val);
      if (v.find("close") != std::string::npos) h.keep_alive = false;
      if (v.find("keep-alive") != std::string::npos) h.keep_alive = true;
    } else if (key == "expect") {
      if (lower(val) != "100-continue") return error(417, "unsupported Expect header");
      h.expect_continue = true;
    }
  }
  if (h.content_length > limits.max_body_bytes)
    return error(
        413, "the request body is larger than " + std::to_string(limits.max_body_bytes) + " bytes");
  out.state = HttpParse::State::kDone;
  return out;
}

std::optional<std::string> static_file_path(const std::string& p) {
  if (p.empty() || p[0] != '/') return std::nullopt;
  if (p.find('\0') != std::string::npos || p.find('\\') != std::string::npos) return std::nullopt;
  size_t a = 1;
  while (a <= p.size()) {
    size_t e = p.find('/', a);
    if (e == std::string::npos) e = p.size();
    const std::string seg = p.substr(a, e - a);
    if (seg == ".." || seg == ".") return std::nullopt;
    a = e + 1;
  }
  if (p.back() == '/') return p + "index.html";
  return p;
}

std::string mime_type(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash))
    return "application/octet-stream";
  const std::string ext = lower(path.substr(dot + 1));
  static const std::pair<const char*, const char*> kTypes[] = {
      {"html", "text/html; charset=utf-8"},
      {"htm", "text/html; charset=utf-8"},
      {"js", "text/javascript"},
      {"mjs", "text/javascript"},
      {"css", "text/css"},
      {"json", "application/json"},
      {"map", "application/json"},
      {"glb", "model/gltf-binary"},
      {"gltf", "model/gltf+json"},
      {"wasm", "application/wasm"},
      {"png", "image/png"},
      {"jpg", "image/jpeg"},
      {"jpeg", "image/jpeg"},
      {"gif", "image/gif"},
      {"svg", "image/svg+xml"},
      {"ico", "image/x-icon"},
      {"txt", "text/plain; charset=utf-8"},
      {"md", "text/plain; charset=utf-8"},
      {"woff2", "font/woff2"},
  };
  for (const auto& [e, t] : kTypes)
    if (ext == e) return t;
  return "application/octet-stream";
}

}  // namespace stmc::server
