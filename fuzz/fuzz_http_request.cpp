// The server's request side without sockets: the HTTP head (server/http_request.cpp), the
// static-file path check, and the validation of a JSON body (server/request_validation.cpp):
// parse_json_body, one timeline, the location of its errors.
#include "fuzz_support.h"
#include "server/http_request.h"
#include "server/request_validation.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace stmc::server;
  const std::string s = stmc::fuzz::input(data, size);
  HttpLimits limits;
  limits.max_body_bytes = 64 * 1024;
  const HttpParse p = parse_http_head(s, limits);
  if (p.state == HttpParse::State::kDone) {
    (void)static_file_path(p.head.path);
    (void)mime_type(p.head.path);
    if (p.head.head_bytes > s.size()) __builtin_trap();
  }
  // The body: everything after the head, or the whole input when there is none.
  const std::string body = p.state == HttpParse::State::kDone ? s.substr(p.head.head_bytes) : s;
  try {
    const nlohmann::json doc = parse_json_body(body);
    if (doc.contains("timeline")) {
      try {
        (void)parse_one_timeline(doc["timeline"], "timeline");
      } catch (const ApiError& e) {
        for (const auto& fe : e.errors()) (void)field_error_json(fe);
        (void)locate_error(e.what());
      }
    }
  } catch (const ApiError& e) {
    (void)error_json(e);
  } catch (const stmc::Error&) {
  }
  return 0;
}
