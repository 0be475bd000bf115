#include "server/http_server.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <exception>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "core/file_util.h"
#include "core/json_input.h"
#include "server/http_request.h"
#include "stmc/error.h"

namespace stmc::server {

namespace {

using Clock = std::chrono::steady_clock;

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

const char* reason(int status) {
  switch (status) {
    case 100:
      return "Continue";
    case 200:
      return "OK";
    case 201:
      return "Created";
    case 202:
      return "Accepted";
    case 204:
      return "No Content";
    case 400:
      return "Bad Request";
    case 404:
      return "Not Found";
    case 405:
      return "Method Not Allowed";
    case 408:
      return "Request Timeout";
    case 409:
      return "Conflict";
    case 411:
      return "Length Required";
    case 413:
      return "Payload Too Large";
    case 414:
      return "URI Too Long";
    case 417:
      return "Expectation Failed";
    case 422:
      return "Unprocessable Entity";
    case 431:
      return "Request Header Fields Too Large";
    case 500:
      return "Internal Server Error";
    case 501:
      return "Not Implemented";
    case 503:
      return "Service Unavailable";
    case 505:
      return "HTTP Version Not Supported";
    default:
      return "Status";
  }
}

std::string error_body(const std::string& message) {
  return "{\"error\":" + nlohmann::json(core::bounded_message(message, 1024)).dump() + "}\n";
}

ApiResponse error_response(int status, const std::string& message) {
  ApiResponse r;
  r.status = status;
  r.body = error_body(message);
  return r;
}

// The bytes on the wire for a response; `head_only` for HEAD (the length of the body it
// would have).
std::string serialize(const ApiResponse& r, bool keep_alive, bool no_store, bool head_only) {
  std::string out = "HTTP/1.1 " + std::to_string(r.status) + " " + reason(r.status) + "\r\n";
  out += "Content-Type: " + r.content_type + "\r\n";
  out += "Content-Length: " + std::to_string(r.body.size()) + "\r\n";
  out += keep_alive ? "Connection: keep-alive\r\n" : "Connection: close\r\n";
  if (no_store) out += "Cache-Control: no-store\r\n";
  out += "X-Content-Type-Options: nosniff\r\n";
  for (const auto& [k, v] : r.headers) {
    bool clean = true;
    for (char c : k + v) clean &= c != '\r' && c != '\n';
    if (clean) out += k + ": " + v + "\r\n";
  }
  out += "\r\n";
  if (!head_only) out += r.body;
  return out;
}

void set_nonblocking(int fd) {
  const int flags = ::fcntl(fd, F_GETFL, 0);
  ::fcntl(fd, F_SETFL, flags | O_NONBLOCK);
}

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

}  // namespace

struct HttpServer::Impl {
  enum class State { kReading, kWaiting, kWriting, kDraining };
  struct Conn {
    int fd = -1;
    uint64_t id = 0;
    State state = State::kReading;
    std::string in;
    std::string out;
    size_t out_pos = 0;
    bool close_after = false;
    bool continue_sent = false;
    bool has_head = false;
    HttpRequestHead head;
    Clock::time_point request_start;  // first byte of the current request (or idle start)
    Clock::time_point write_start;
    bool idle = true;   // no byte of the next request yet
    bool held = false;  // a complete request waits for room among the handlers' jobs
    int served = 0;
  };
  struct Job {
    uint64_t conn;
    HttpRequestHead head;
    std::string body;
  };
  struct Done {
    uint64_t conn;
    std::string bytes;
    bool close;
  };

  const Api& api;
  HttpServerOptions opt;
  HttpLimits limits;
  int listen_fd = -1;
  int wake[2] = {-1, -1};
  std::atomic<bool> stopping{false};
  std::atomic<bool> running{false};
  std::string three;
  bool have_index = false;

  std::mutex mu;  // jobs, done
  std::condition_variable cv;
  std::deque<Job> jobs;
  std::vector<Done> done;
  std::vector<std::thread> workers;
  bool workers_stop = false;

  std::map<uint64_t, Conn> conns;
  uint64_t next_id = 1;

  Impl(const Api& a, HttpServerOptions o) : api(a), opt(std::move(o)) {
    limits.max_header_bytes = opt.max_header_bytes;
    limits.max_header_count = opt.max_header_count;
    limits.max_body_bytes = api.config().max_body_bytes;
    three = opt.three_dir;
    if (three.empty() && !opt.web_root.empty()) three = opt.web_root + "/node_modules/three";
    have_index = is_file(opt.web_root + "/index.html");
    if (::pipe(wake) != 0) throw_io("stmc serve: cannot create a pipe");
    set_nonblocking(wake[0]);
    set_nonblocking(wake[1]);
  }
  ~Impl() {
    for (auto& [id, c] : conns) ::close(c.fd);
    if (listen_fd >= 0) ::close(listen_fd);
    ::close(wake[0]);
    ::close(wake[1]);
  }

  void poke() {
    const char b = 1;
    [[maybe_unused]] const ssize_t n = ::write(wake[1], &b, 1);
  }

  // ---- handlers (worker threads, and the loop for /api/health) ----

  ApiResponse static_file(const HttpRequestHead& h) const {
    if (h.method != "GET" && h.method != "HEAD")
      return error_response(405, "method " + core::excerpt(h.method, 16) + " is not allowed for " +
                                     core::excerpt(h.path, 200));
    const auto rel = static_file_path(h.path);
    if (!rel) {
      // A NUL or a backslash is a malformed path; a "." or ".." segment names nothing we serve.
      const bool malformed =
          h.path.find('\0') != std::string::npos || h.path.find('\\') != std::string::npos;
      return error_response(malformed ? 400 : 404, (malformed ? "bad path: " : "not found: ") +
                                                       core::excerpt(h.path, 200));
    }
    std::string file;
    const std::string vendor = "/vendor/three/";
    if (rel->rfind(vendor, 0) == 0 && is_dir(three)) {
      file = three + rel->substr(vendor.size() - 1);
    } else if (*rel == "/index.html" && !have_index) {
      ApiResponse r;
      r.content_type = "text/html; charset=utf-8";
      r.body = kPlaceholderPage;
      return r;
    } else if (is_dir(opt.web_root)) {
      file = opt.web_root + *rel;
    }
    if (!file.empty() && is_dir(file)) file += "/index.html";
    if (file.empty() || !is_file(file))
      return error_response(404, "not found: " + core::excerpt(h.path, 200));
    ApiResponse r;
    try {
      r.body = core::read_file(file, opt.max_static_file_bytes, "a served file");
    } catch (const Error&) {
      return error_response(404, "not found: " + core::excerpt(h.path, 200));
    }
    r.content_type = mime_type(file);
    return r;
  }

  // The response bytes for one request.
  std::string respond(const HttpRequestHead& h, std::string body, bool keep_alive) const {
    const bool head_only = h.method == "HEAD";
    if (h.path == "/api" || h.path.rfind("/api/", 0) == 0) {
      ApiRequest r;
      r.method = head_only ? "GET" : h.method;
      r.path = h.path;
      for (const auto& [k, v] : h.query) r.query.emplace(k, v);
      r.body = std::move(body);
      ApiResponse out;
      try {
        out = api.handle(r);  // noexcept, but be safe
      } catch (const std::exception& e) {
        out = error_response(500, std::string("internal error: ") + e.what());
      }
      return serialize(out, keep_alive, true, head_only);
    }
    return serialize(static_file(h), keep_alive, false, head_only);
  }

  void worker_main() {
    for (;;) {
      Job job;
      {
        std::unique_lock<std::mutex> lock(mu);
        cv.wait(lock, [&] { return workers_stop || !jobs.empty(); });
        if (jobs.empty()) return;
        job = std::move(jobs.front());
        jobs.pop_front();
      }
      const bool keep = job.head.keep_alive;
      std::string bytes = respond(job.head, std::move(job.body), keep);
      {
        std::lock_guard<std::mutex> lock(mu);
        done.push_back(Done{job.conn, std::move(bytes), !keep});
      }
      poke();
    }
  }

  // ---- the loop ----

  void start_response(Conn& c, std::string bytes, bool close) {
    c.out = std::move(bytes);
    c.out_pos = 0;
    c.close_after = close;
    c.state = State::kWriting;
    c.write_start = Clock::now();
  }

  // A response that ends the connection (errors found while reading the request).
  void fail(Conn& c, int status, const std::string& message) {
    start_response(c, serialize(error_response(status, message), false, true, false), true);
  }

  // Looks at the buffered input: a complete request goes to a worker (or is answered here).
  void advance(Conn& c) {
    while (c.state == State::kReading) {
      if (c.in.empty()) return;
      if (c.idle) {
        c.idle = false;
        c.request_start = Clock::now();
      }
      if (!c.has_head) {
        HttpParse p = parse_http_head(c.in, limits);
        if (p.state == HttpParse::State::kIncomplete) return;
        if (p.state == HttpParse::State::kError) return fail(c, p.status, p.message);
        c.head = std::move(p.head);
        c.has_head = true;
        c.continue_sent = false;
      }
      const size_t need = c.head.head_bytes + c.head.content_length;
      if (c.in.size() < need) {
        if (c.head.expect_continue && !c.continue_sent) {
          c.continue_sent = true;
          const char* msg = "HTTP/1.1 100 Continue\r\n\r\n";
          [[maybe_unused]] const ssize_t n = ::send(c.fd, msg, std::strlen(msg), MSG_NOSIGNAL);
        }
        return;
      }
      const bool health = c.head.method == "GET" && c.head.path == "/api/health";
      if (!health) {
        // Back-pressure: with max_waiting requests queued for the handlers, this one stays in
        // its buffer (and the connection is not read) until a handler frees a place.
        std::lock_guard<std::mutex> lock(mu);
        c.held = jobs.size() >= opt.max_waiting;
        if (c.held) return;
      }
      HttpRequestHead head = std::move(c.head);
      std::string body = c.in.substr(head.head_bytes, head.content_length);
      c.in.erase(0, need);
      c.has_head = false;
      c.idle = true;
      ++c.served;
      if (c.served >= opt.max_requests_per_connection || stopping) head.keep_alive = false;
      if (health) {
        // On the loop: cheap, and it must answer while every worker is busy.
        const bool keep = head.keep_alive;
        start_response(c, respond(head, std::move(body), keep), !keep);
        return;
      }
      std::unique_lock<std::mutex> lock(mu);
      jobs.push_back(Job{c.id, std::move(head), std::move(body)});
      lock.unlock();
      cv.notify_one();
      c.state = State::kWaiting;
    }
  }

  void close_conn(uint64_t id) {
    auto it = conns.find(id);
    if (it == conns.end()) return;
    ::close(it->second.fd);
    conns.erase(it);
  }

  // After a final response: stop sending, read what the client still sends for a moment (so
  // that it sees the response rather than a reset), then close.
  void linger(Conn& c) {
    ::shutdown(c.fd, SHUT_WR);
    c.state = State::kDraining;
    c.write_start = Clock::now();
    c.in.clear();
  }

  void on_readable(Conn& c) {
    char buf[1 << 16];
    for (;;) {
      const ssize_t n = ::recv(c.fd, buf, sizeof buf, 0);
      if (n > 0) {
        if (c.state == State::kDraining) continue;
        c.in.append(buf, static_cast<size_t>(n));
        // Never buffer more than one request's worth (head + body) ahead.
        const size_t cap = limits.max_header_bytes + 4 + limits.max_body_bytes;
        if (c.in.size() > cap + sizeof buf) break;
        if (static_cast<size_t>(n) < sizeof buf) break;
        continue;
      }
      if (n == 0) {  // the client closed its side
        if (c.state == State::kReading || c.state == State::kDraining) return close_conn(c.id);
        return;
      }
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) break;
      return close_conn(c.id);
    }
    if (c.state == State::kReading) advance(c);
  }

  void on_writable(Conn& c) {
    while (c.out_pos < c.out.size()) {
      const ssize_t n =
          ::send(c.fd, c.out.data() + c.out_pos, c.out.size() - c.out_pos, MSG_NOSIGNAL);
      if (n > 0) {
        c.out_pos += static_cast<size_t>(n);
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return;
      return close_conn(c.id);
    }
    c.out.clear();
    c.out_pos = 0;
    if (c.close_after || stopping) return linger(c);
    c.state = State::kReading;
    c.idle = true;
    c.request_start = Clock::now();
    advance(c);  // a pipelined request may be buffered already
  }

  // At capacity: the connection that has waited longest while still sending (or idle) goes.
  bool evict_one() {
    const Conn* victim = nullptr;
    for (const auto& [id, c] : conns) {
      if ((c.state != State::kReading || c.held) && c.state != State::kDraining) continue;
      if (!victim || c.request_start < victim->request_start) victim = &c;
    }
    if (!victim) return false;
    close_conn(victim->id);
    return true;
  }

  void accept_all() {
    for (;;) {
      const int fd = ::accept4(listen_fd, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd < 0) return;  // EAGAIN, or a transient error (EMFILE): try again next round
      if (conns.size() >= opt.max_connections && !evict_one()) {
        const std::string r = serialize(error_response(503, "too many connections; retry shortly"),
                                        false, true, false);
        [[maybe_unused]] const ssize_t n = ::send(fd, r.data(), r.size(), MSG_NOSIGNAL);
        ::close(fd);
        continue;
      }
      const int one = 1;
      ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
      Conn c;
      c.fd = fd;
      c.id = next_id++;
      c.request_start = Clock::now();
      conns.emplace(c.id, std::move(c));
    }
  }

  // Deadlines: the seconds until the next one (for poll), closing the connections past theirs.
  double enforce_deadlines() {
    double next = 1.0;
    std::vector<uint64_t> expired;
    for (auto& [id, c] : conns) {
      double left = 1e9;
      if (c.state == State::kReading && c.held) {
        left = 1e9;  // a complete request, waiting for a handler
      } else if (c.state == State::kReading) {
        const double limit =
            c.idle ? opt.idle_timeout_s : (c.has_head ? opt.body_timeout_s : opt.head_timeout_s);
        left = limit - seconds_since(c.request_start);
        if (left <= 0) {
          if (c.idle) {
            expired.push_back(id);
          } else {
            fail(c, 408,
                 c.has_head ? "the request body did not arrive in time"
                            : "the request head did not arrive in time");
            left = opt.write_timeout_s;
          }
        }
      } else if (c.state == State::kWriting) {
        left = opt.write_timeout_s - seconds_since(c.write_start);
        if (left <= 0) expired.push_back(id);
      } else if (c.state == State::kDraining) {
        left = 2.0 - seconds_since(c.write_start);
        if (left <= 0) expired.push_back(id);
      }
      next = std::min(next, std::max(left, 0.0));
    }
    for (uint64_t id : expired) close_conn(id);
    return next;
  }

  void take_done() {
    std::vector<Done> ready;
    {
      std::lock_guard<std::mutex> lock(mu);
      ready.swap(done);
    }
    for (auto& d : ready) {
      auto it = conns.find(d.conn);
      if (it == conns.end()) continue;  // the client went away
      start_response(it->second, std::move(d.bytes), d.close);
      on_writable(it->second);
    }
  }

  void loop() {
    for (int i = 0; i < std::max(opt.workers, 1); ++i)
      workers.emplace_back([this] { worker_main(); });
    Clock::time_point stop_at{};
    std::vector<pollfd> fds;
    std::vector<uint64_t> ids;
    for (;;) {
      if (stopping && stop_at == Clock::time_point{}) {
        stop_at = Clock::now();
        if (listen_fd >= 0) {
          ::close(listen_fd);
          listen_fd = -1;
        }
        // Idle connections go now; those inside a request finish it (up to 5 s).
        std::vector<uint64_t> idle;
        for (auto& [id, c] : conns)
          if (c.state == State::kReading && c.idle && c.in.empty()) idle.push_back(id);
        for (uint64_t id : idle) close_conn(id);
      }
      if (stopping && (conns.empty() || seconds_since(stop_at) > 5)) break;
      const double wait_s = enforce_deadlines();
      fds.clear();
      ids.clear();
      fds.push_back(pollfd{wake[0], POLLIN, 0});
      ids.push_back(0);
      if (listen_fd >= 0) {
        fds.push_back(pollfd{listen_fd, POLLIN, 0});
        ids.push_back(0);
      }
      for (auto& [id, c] : conns) {
        if (c.state == State::kWaiting || c.held) continue;  // nothing to read or write now
        short ev = 0;
        if (c.state == State::kReading || c.state == State::kDraining) ev = POLLIN;
        if (c.state == State::kWriting) ev = POLLOUT;
        if (c.state == State::kReading &&
            c.in.size() > limits.max_header_bytes + 4 + limits.max_body_bytes)
          ev = 0;  // a full buffer: let the client wait (TCP flow control)
        fds.push_back(pollfd{c.fd, ev, 0});
        ids.push_back(id);
      }
      const int timeout_ms = static_cast<int>(std::clamp(wait_s * 1000.0 + 1, 1.0, 1000.0));
      const int n = ::poll(fds.data(), fds.size(), timeout_ms);
      if (n < 0 && errno != EINTR) break;
      size_t k = 0;
      if (fds[k].revents & POLLIN) {
        char buf[256];
        while (::read(wake[0], buf, sizeof buf) > 0) {
        }
      }
      ++k;
      if (listen_fd >= 0) {
        if (fds[k].revents & POLLIN) accept_all();
        ++k;
      }
      for (; k < fds.size(); ++k) {
        if (!fds[k].revents) continue;
        auto it = conns.find(ids[k]);
        if (it == conns.end()) continue;
        Conn& c = it->second;
        if (fds[k].revents & (POLLERR | POLLNVAL)) {
          close_conn(c.id);
          continue;
        }
        if (fds[k].revents & POLLOUT) {
          on_writable(c);
        } else if (fds[k].revents & (POLLIN | POLLHUP)) {
          on_readable(c);
        }
      }
      take_done();
      // Handlers freed places: the held requests go on, oldest connection first.
      for (auto& [id, c] : conns) {
        if (!c.held) continue;
        {
          std::lock_guard<std::mutex> lock(mu);
          if (jobs.size() >= opt.max_waiting) break;
        }
        c.held = false;
        advance(c);
        if (c.held) break;
      }
    }
    {
      std::lock_guard<std::mutex> lock(mu);
      workers_stop = true;
      jobs.clear();
    }
    cv.notify_all();
    for (auto& t : workers) t.join();
    workers.clear();
    std::vector<uint64_t> all;
    for (auto& [id, c] : conns) all.push_back(id);
    for (uint64_t id : all) close_conn(id);
  }
};

HttpServer::HttpServer(const Api& api, HttpServerOptions options)
    : impl_(std::make_unique<Impl>(api, options)), options_(std::move(options)) {}

HttpServer::~HttpServer() {
  stop();
}

int HttpServer::bind() {
  if (options_.port < 0 || options_.port > 65535)
    throw_invalid("--port " + std::to_string(options_.port) + " is not in 0..65535");
  const std::string where =
      options_.host + (options_.port == 0 ? " (any port)" : ":" + std::to_string(options_.port));
  addrinfo hints = {};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE;
  addrinfo* res = nullptr;
  const std::string port = std::to_string(options_.port);
  if (::getaddrinfo(options_.host.c_str(), port.c_str(), &hints, &res) != 0 || !res)
    throw_io("cannot listen on " + where + " (unknown address); choose another with --host");
  int fd = -1;
  std::string why;
  for (addrinfo* a = res; a && fd < 0; a = a->ai_next) {
    fd = ::socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) continue;
    const int one = 1;
    ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (::bind(fd, a->ai_addr, a->ai_addrlen) != 0 || ::listen(fd, 1024) != 0) {
      why = std::strerror(errno);
      ::close(fd);
      fd = -1;
    }
  }
  ::freeaddrinfo(res);
  if (fd < 0)
    throw_io("cannot listen on " + where + " (" + why +
             "; the port is in use, or the address is not this machine's); choose another "
             "with --port N or --host ADDRESS");
  sockaddr_storage ss = {};
  socklen_t len = sizeof ss;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&ss), &len);
  port_ = ntohs(ss.ss_family == AF_INET6 ? reinterpret_cast<sockaddr_in6*>(&ss)->sin6_port
                                         : reinterpret_cast<sockaddr_in*>(&ss)->sin_port);
  impl_->listen_fd = fd;
  return port_;
}

void HttpServer::run() {
  if (port_ == 0 || impl_->listen_fd < 0) throw_internal("HttpServer::run before bind()");
  impl_->running = true;
  impl_->loop();
  impl_->running = false;
}

void HttpServer::stop() {
  if (!impl_) return;
  impl_->stopping = true;
  impl_->poke();
}

std::string HttpServer::url() const {
  const bool v6 = options_.host.find(':') != std::string::npos;
  return "http://" + (v6 ? "[" + options_.host + "]" : options_.host) + ":" +
         std::to_string(port_) + "/";
}

}  // namespace stmc::server
