// The HTTP side of `stmc serve`: routes /api/* to the Api and serves the web app's static files.
// One event-loop thread (poll) reads requests and writes responses on every connection; a few
// worker threads run the handlers. A slow client (slowloris, a slow reader) holds only a
// connection slot and its buffers, never a thread, and every phase has a deadline; when all
// slots are taken the oldest connection still sending its head makes room. GET /api/health is
// answered on the loop itself, so it stays fast however busy the workers are. The limits are
// listed in docs/reliability.md.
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

  // Limits (docs/reliability.md). The body limit is the Api's max_body_bytes.
  size_t max_connections = 256;  // open at once; then the oldest still sending makes room
  int workers = 8;               // handler threads
  size_t max_waiting = 64;       // requests queued for the workers; then the next ones wait
                                 // in their connections' buffers (back-pressure)
  size_t max_header_bytes = 16 * 1024;
  size_t max_header_count = 100;
  double head_timeout_s = 10;   // first byte of a request to its complete head
  double body_timeout_s = 30;   // first byte of a request to its complete body
  double idle_timeout_s = 5;    // keep-alive: between requests
  double write_timeout_s = 30;  // a response, fully written
  int max_requests_per_connection = 1000;
  size_t max_static_file_bytes = size_t(64) << 20;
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
