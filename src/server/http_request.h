// The request side of HTTP/1.1 for `stmc serve`, without sockets: the head (request line and
// headers) parsed and bounded, the target split into a percent-decoded path and query, and the
// static-file path checked. http_server.cpp feeds it bytes; the fuzz harness feeds it anything.
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace stmc::server {

// Limits of one request (docs/reliability.md).
struct HttpLimits {
  size_t max_header_bytes = 16 * 1024;  // request line + headers
  size_t max_header_count = 100;
  size_t max_body_bytes = 1 << 20;
  size_t max_target_bytes = 8 * 1024;
};

struct HttpRequestHead {
  std::string method;                                        // "GET"
  std::string target;                                        // "/api/jobs?x=1" as sent
  std::string path;                                          // "/api/jobs", percent-decoded
  std::map<std::string, std::string> query;                  // decoded; the first of repeated keys
  int minor_version = 1;                                     // HTTP/1.<minor>
  std::vector<std::pair<std::string, std::string>> headers;  // names lower-cased
  size_t content_length = 0;
  bool keep_alive = true;
  bool expect_continue = false;
  size_t head_bytes = 0;  // bytes of the head, its blank line included
  const std::string* header(const std::string& lower_name) const;
};

// The outcome of looking at the start of a connection's input.
struct HttpParse {
  enum class State { kIncomplete, kDone, kError } state = State::kIncomplete;
  HttpRequestHead head;  // kDone
  int status = 0;        // kError: 400, 405, 411, 413, 414, 431, 501, 505
  std::string message;   // kError: what is wrong (bounded)
};

// Parses the head at the start of `input` (the body, if any, follows head.head_bytes).
// kIncomplete while the blank line has not arrived and the head is within the limits.
HttpParse parse_http_head(std::string_view input, const HttpLimits& limits);

// Percent-decoding of a path (no '+' rule) or of a query part ('+' is a space). nullopt for
// a malformed escape.
std::optional<std::string> percent_decode(std::string_view s, bool plus_is_space);

// The file a static path names under its root, or nullopt when it may not be served: a NUL or
// a backslash, a ".." or "." segment, or no leading '/'. "/" and paths ending in '/' name
// index.html.
std::optional<std::string> static_file_path(const std::string& decoded_path);

// The Content-Type of a static file, from its extension (lower-cased).
std::string mime_type(const std::string& path);

}  // namespace stmc::server
