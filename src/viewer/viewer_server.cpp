// The socket loop of `pointvis view` (viewer.h): cpp-httplib (Debian's libcpp-httplib-dev) passing
// every request to handle_viewer_request. Nothing here decides what a request means.
#include <httplib.h>
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <mutex>
#include <thread>

#include "pointvis/error.h"
#include "pointvis/viewer.h"

namespace pointvis {

bool is_loopback_host(const std::string& host) {
  if (host == "localhost" || host == "::1" || host == "[::1]") return true;
  // 127.0.0.0/8 written as a dotted quad.
  if (host.rfind("127.", 0) != 0) return false;
  int dots = 0;
  for (char c : host) {
    if (c == '.') ++dots;
    else if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  }
  return dots == 3;
}

struct ViewerServer::Impl {
  const ViewerScene& scene;
  ViewerWorkspace workspace;
  httplib::Server server;
  std::string host;
  int port = 0;
  // cpp-httplib's stop() does nothing when it comes before listen_after_bind() has started, and
  // the loop then runs for ever: run() and stop() agree through these who goes first.
  std::mutex lifecycle;
  bool stop_requested = false;
  bool started = false;
  std::atomic<bool> finished{false};

  explicit Impl(const ViewerScene& s) : scene(s) {}

  // Names this server answers to: a page from another site that resolves its own name to this
  // address (DNS rebinding) sends its own Host and is refused.
  bool host_allowed(const std::string& value) const {
    std::string suffix = ":";  // built by append: "literal" + string trips GCC 12's -Wrestrict
    suffix += std::to_string(port);
    if (value.size() <= suffix.size() || value.compare(value.size() - suffix.size(), suffix.size(), suffix) != 0)
      return false;
    const std::string name = value.substr(0, value.size() - suffix.size());
    const bool bracketed = name.size() == host.size() + 2 && name.front() == '[' && name.back() == ']' &&
                           name.compare(1, host.size(), host) == 0;  // an IPv6 host
    if (name == host || bracketed) return true;
    if (is_loopback_host(host)) return is_loopback_host(name);
    // Bound to a wider address (0.0.0.0, a LAN address): whatever name the user typed reaches it.
    return true;
  }

  void handle(const httplib::Request& req, httplib::Response& res) {
    if (!host_allowed(req.get_header_value("Host"))) {
      res.status = 403;
      res.set_content("this server answers to " + host + ":" + std::to_string(port) + " only\n", "text/plain");
      return;
    }
    ViewerRequest request{req.method, req.path, req.body};
    ViewerResponse response = handle_viewer_request(scene, workspace, request);
    res.status = response.status;
    for (const auto& [name, value] : response.headers) res.set_header(name, value);
    res.set_header("X-Content-Type-Options", "nosniff");
    res.set_header("Cache-Control", "no-store");
    res.set_content(std::move(response.body), response.content_type);
  }
};

ViewerServer::ViewerServer(const ViewerScene& scene, const ViewerServerSettings& settings)
    : impl_(std::make_unique<Impl>(scene)) {
  if (!(settings.read_timeout_s > 0 && settings.read_timeout_s <= 3600))
    throw_bad_argument("read timeout " + std::to_string(settings.read_timeout_s) + " s: expected (0, 3600]");
  if (settings.port < 0 || settings.port > 65535)
    throw_bad_argument("port " + std::to_string(settings.port) + ": expected 0 (any free port) .. 65535");
  Impl& s = *impl_;
  s.host = settings.host;
  s.server.set_payload_max_length(kMaxViewerRequestBytes);
  // cpp-httplib's default sets SO_REUSEPORT, which lets a second server (a second `pointvis view
  // --port N`, or another user's program) bind the same port and take half the connections.
  // SO_REUSEADDR alone still allows a restart on a port in TIME_WAIT.
  s.server.set_socket_options([](int sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  const auto read_timeout_us = static_cast<long long>(settings.read_timeout_s * 1e6);
  s.server.set_read_timeout(static_cast<time_t>(read_timeout_us / 1000000), static_cast<time_t>(read_timeout_us % 1000000));
  s.server.set_write_timeout(30, 0);
  s.server.set_keep_alive_max_count(1000);
  auto handler = [&s](const httplib::Request& req, httplib::Response& res) { s.handle(req, res); };
  s.server.Get(".*", handler);
  s.server.Post(".*", handler);
  s.server.Put(".*", handler);
  s.server.Delete(".*", handler);
  s.server.Patch(".*", handler);
  s.server.Options(".*", handler);
  s.server.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
    res.status = 500;
    res.set_content("internal error\n", "text/plain");
  });
  // cpp-httplib answers what it cannot parse (bad request lines, oversized headers or bodies)
  // itself, with 400 / 413 / 414; give those a body too.
  s.server.set_error_handler([](const httplib::Request&, httplib::Response& res) {
    if (res.body.empty()) res.set_content("bad request (status " + std::to_string(res.status) + ")\n", "text/plain");
  });
  if (settings.port == 0) {
    s.port = s.server.bind_to_any_port(settings.host);
    if (s.port <= 0) throw_bad_argument("cannot listen on " + settings.host + " (no free port, or not an address of this machine)");
  } else {
    if (!s.server.bind_to_port(settings.host, settings.port))
      throw_bad_argument("cannot listen on " + settings.host + ":" + std::to_string(settings.port) +
                         " (in use, or not an address of this machine)");
    s.port = settings.port;
  }
}

ViewerServer::~ViewerServer() { stop(); }

int ViewerServer::port() const { return impl_->port; }

std::string ViewerServer::url() const {
  const std::string& h = impl_->host;
  const std::string shown = h == "0.0.0.0" ? "127.0.0.1" : h.find(':') != std::string::npos ? "[" + h + "]" : h;
  return "http://" + shown + ":" + std::to_string(impl_->port) + "/";
}

void ViewerServer::run() {
  Impl& s = *impl_;
  {
    std::lock_guard lock(s.lifecycle);
    if (s.stop_requested) return;
    s.started = true;
  }
  s.server.listen_after_bind();
  s.finished = true;
}

void ViewerServer::stop() {
  Impl& s = *impl_;
  {
    std::lock_guard lock(s.lifecycle);
    s.stop_requested = true;
    if (!s.started) return;  // run() will see the request and return at once
  }
  // run() has started: wait until its loop is up (or it gave up), so that stop() reaches it.
  while (!s.server.is_running() && !s.finished) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  s.server.stop();
}

}  // namespace pointvis
