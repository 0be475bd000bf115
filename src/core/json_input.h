// JSON from outside (files, request bodies) read strictly: a syntax error, a number that does
// not fit a double (1e400), a key given twice in one object and nesting deeper than a bound are
// all reported as one JsonInputError, never as an exception of the JSON library. The readers
// word the message for their input (file:line:column, a JSON path, an HTTP 400).
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

namespace stmc::core {

// Nesting bound of every JSON input (docs/reliability.md): the deepest input we read, a
// {"timelines": [...]} file, nests 8 levels.
inline constexpr int kMaxJsonDepth = 64;

struct JsonInputError {
  // 0-based byte offset of a syntax error, or std::string::npos when the problem has a path.
  size_t byte = std::string::npos;
  // The JSON path of a duplicate key or a too-deep value ("tracks[0].intervals[1]"; "" for the
  // top level), when byte is npos.
  std::string path;
  // What is wrong, with input quoted as a bounded excerpt.
  std::string message;
};

// Parses `text` into `out`; the error when it cannot (out is then unspecified).
std::optional<JsonInputError> parse_json_input(std::string_view text, nlohmann::json& out,
                                               int max_depth = kMaxJsonDepth);

// Where and what, for a message: "byte N: what" (1-based), "path: what", or "what" at the top.
std::string describe(const JsonInputError& e);

// At most `max_bytes` of `s` for a message: longer text is cut (at a UTF-8 boundary) and ends
// with "... (N bytes)".
std::string excerpt(std::string_view s, size_t max_bytes = 80);

// A message cut to `max_bytes` (its head and tail kept): what the CLI prints and the server
// answers, so that no input can make an error message large.
std::string bounded_message(const std::string& message, size_t max_bytes = 4096);

}  // namespace stmc::core
