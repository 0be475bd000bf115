// The HTTP side of `stmc serve`: cpp-httplib (Debian libcpp-httplib-dev) routes /api/* to the
// Api and serves the web app's static files. This is the only file that sees httplib.
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include "server/api.h"

namespace stmc::server {

struct HttpServerOptions {
  std::string host = "127.0.0.1";  // loopback by default: the API has no authentication
  int port = 8080;                 // 0: any free port (tests)
  std::string web_root;            // the web app (index.html); empty: a placeholder page at /
  // Served at /vendor/three/ (three.js from npm); empty: <web_root>/node_modules/three.
  std::string three_dir;
};

class HttpServer {
 public:
  HttpServer(const Api& api, HttpServerOptions options);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Binds the socket; returns the port (the chosen one when options.port is 0). Throws
  // Error(kIo) naming host and port when it cannot (port in use, bad address).
  int bind();
  // Serves until stop() (from any thread or a signal watcher). Needs bind() first.
  void run();
  // Stops run(): open connections finish their current request. Safe to call more than once.
  void stop();
  int port() const { return port_; }
  // "http://127.0.0.1:8080/"
  std::string url() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  HttpServerOptions options_;
  int port_ = 0;
};

}  // namespace stmc::server
