#include "server/http_server.h"

#include <httplib.h>
#include <sys/stat.h>

#include <exception>

#include "stmc/error.h"

namespace stmc::server {

namespace {

bool is_dir(const std::string& p) {
  struct stat st;
  return !p.empty() && ::stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

bool is_file(const std::string& p) {
  struct stat st;
  return !p.empty() && ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

const char* kPlaceholderPage =
    "<!doctype html><html><head><meta charset=\"utf-8\"><title>stmc serve</title></head><body>"
    "<h1>stmc serve</h1><p>The web app is not installed here (start the server with "
    "<code>--web DIR</code>, the folder holding <code>index.html</code>). The HTTP API works: "
    "<a href=\"/api/health\">/api/health</a>; see docs/api.md.</p></body></html>\n";

// A JSON body for the errors httplib answers itself (413 payload too large, 404 for a missing
// static file, 400 for a malformed request).
std::string status_message(int status, const httplib::Request& req) {
  switch (status) {
    case 400:
      return "bad request";
    case 404:
      return "not found: " + req.path;
    case 413:
      return "the request body is too large (see \"limits\" in /api/health)";
    default:
      return "HTTP " + std::to_string(status);
  }
}

std::string json_escape(const std::string& s) {
  return nlohmann::json(s).dump();
}

}  // namespace

struct HttpServer::Impl {
  httplib::Server http;
};

HttpServer::HttpServer(const Api& api, HttpServerOptions options)
    : impl_(std::make_unique<Impl>()), options_(std::move(options)) {
  httplib::Server& s = impl_->http;
  s.set_payload_max_length(api.config().max_body_bytes);
  s.set_read_timeout(10, 0);
  s.set_write_timeout(30, 0);
  s.set_keep_alive_timeout(5);

  const auto forward = [&api](const httplib::Request& req, httplib::Response& res) {
    ApiRequest r;
    r.method = req.method;
    r.path = req.path;
    for (const auto& [k, v] : req.params) r.query.emplace(k, v);  // the first of repeated keys
    r.body = req.body;
    const ApiResponse out = api.handle(r);  // noexcept
    res.status = out.status;
    for (const auto& [k, v] : out.headers) res.set_header(k, v);
    res.set_header("Cache-Control", "no-store");
    res.set_content(out.body, out.content_type);
  };
  const std::string api_pattern = R"(/api(/.*)?)";
  s.Get(api_pattern, forward);
  s.Post(api_pattern, forward);
  s.Delete(api_pattern, forward);
  s.Put(api_pattern, forward);
  s.Patch(api_pattern, forward);

  // Static files. /vendor/three/ first: mount points are tried in order, "/" matches all.
  std::string three = options_.three_dir;
  if (three.empty() && !options_.web_root.empty())
    three = options_.web_root + "/node_modules/three";
  if (is_dir(three)) s.set_mount_point("/vendor/three", three);
  const bool have_index = is_file(options_.web_root + "/index.html");
  if (is_dir(options_.web_root)) s.set_mount_point("/", options_.web_root);
  if (!have_index) {
    s.Get("/", [](const httplib::Request&, httplib::Response& res) {
      res.set_content(kPlaceholderPage, "text/html; charset=utf-8");
    });
  }
  for (const auto& [ext, mime] : {std::pair<const char*, const char*>{"mjs", "text/javascript"},
                                  {"js", "text/javascript"},
                                  {"map", "application/json"},
                                  {"glb", "model/gltf-binary"},
                                  {"wasm", "application/wasm"}}) {
    s.set_file_extension_and_mimetype_mapping(ext, mime);
  }

  // Errors httplib produces itself get a JSON body too; ours already have one.
  s.set_error_handler(
      httplib::Server::HandlerWithResponse([](const httplib::Request& req, httplib::Response& res) {
        if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
        res.set_content("{\"error\":" + json_escape(status_message(res.status, req)) + "}\n",
                        "application/json");
        return httplib::Server::HandlerResponse::Handled;
      }));
  s.set_exception_handler(
      [](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
        std::string what = "internal error";
        try {
          if (ep) std::rethrow_exception(ep);
        } catch (const std::exception& e) {
          what += std::string(": ") + e.what();
        } catch (...) {
        }
        res.status = 500;
        res.set_content("{\"error\":" + json_escape(what) + "}\n", "application/json");
      });
}

HttpServer::~HttpServer() {
  stop();
}

int HttpServer::bind() {
  httplib::Server& s = impl_->http;
  if (options_.port == 0) {
    port_ = s.bind_to_any_port(options_.host);
    if (port_ <= 0) throw_io("cannot listen on " + options_.host + " (any port)");
  } else {
    if (options_.port < 0 || options_.port > 65535)
      throw_invalid("--port " + std::to_string(options_.port) + " is not in 0..65535");
    if (!s.bind_to_port(options_.host, options_.port)) {
      throw_io("cannot listen on " + options_.host + ":" + std::to_string(options_.port) +
               " (the port is in use, or the address is not this machine's); choose another "
               "with --port N or --host ADDRESS");
    }
    port_ = options_.port;
  }
  return port_;
}

void HttpServer::run() {
  if (port_ == 0) throw_internal("HttpServer::run before bind()");
  impl_->http.listen_after_bind();
}

void HttpServer::stop() {
  if (impl_) impl_->http.stop();
}

std::string HttpServer::url() const {
  const bool v6 = options_.host.find(':') != std::string::npos;
  return "http://" + (v6 ? "[" + options_.host + "]" : options_.host) + ":" +
         std::to_string(port_) + "/";
}

}  // namespace stmc::server
