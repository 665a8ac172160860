// The server of `pointvis view` (viewer.h): every request that passes the Host check goes to
// handle_viewer_request; the socket loop is the HTTP module's (http_backend.h), loaded when a
// server starts. Nothing here decides what a request means.
#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <mutex>
#include <thread>

#include "pointvis/error.h"
#include "pointvis/viewer.h"
#include "viewer/http_backend.h"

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
  ViewerSceneSlot owned_slot;  // for a scene given whole
  const ViewerSceneSlot& slot;
  ViewerWorkspace workspace;
  std::unique_ptr<detail::HttpBackend> server = detail::load_http_backend();
  std::string host;
  int port = 0;
  // cpp-httplib's stop() does nothing when it comes before its loop has started, and the loop
  // then runs for ever: run() and stop() agree through these who goes first.
  std::mutex lifecycle;
  bool stop_requested = false;
  bool started = false;
  std::atomic<bool> finished{false};

  // The aliasing constructor with no owner: a pointer to the caller's scene, which outlives us.
  explicit Impl(const ViewerScene& s) : owned_slot(std::shared_ptr<const ViewerScene>(std::shared_ptr<void>(), &s)), slot(owned_slot) {}
  explicit Impl(const ViewerSceneSlot& s) : slot(s) {}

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

  void handle(detail::HttpExchange& exchange) {
    if (!host_allowed(exchange.host)) {
      exchange.status = 403;
      exchange.response_body = "this server answers to " + host + ":" + std::to_string(port) + " only\n";
      return;
    }
    ViewerRequest request{exchange.method, exchange.path, exchange.body};
    ViewerResponse response = handle_viewer_request(slot, workspace, request);
    exchange.status = response.status;
    exchange.headers.assign(response.headers.begin(), response.headers.end());
    exchange.headers.emplace_back("X-Content-Type-Options", "nosniff");
    exchange.headers.emplace_back("Cache-Control", "no-store");
    exchange.content_type = std::move(response.content_type);
    exchange.response_body = std::move(response.body);
  }
};

ViewerServer::ViewerServer(const ViewerScene& scene, const ViewerServerSettings& settings)
    : impl_(std::make_unique<Impl>(scene)) {
  start(settings);
}

ViewerServer::ViewerServer(const ViewerSceneSlot& slot, const ViewerServerSettings& settings)
    : impl_(std::make_unique<Impl>(slot)) {
  start(settings);
}

void ViewerServer::start(const ViewerServerSettings& settings) {
  if (!(settings.read_timeout_s > 0 && settings.read_timeout_s <= 3600))
    throw_bad_argument("read timeout " + std::to_string(settings.read_timeout_s) + " s: expected (0, 3600]");
  if (settings.port < 0 || settings.port > 65535)
    throw_bad_argument("port " + std::to_string(settings.port) + ": expected 0 (any free port) .. 65535");
  Impl& s = *impl_;
  s.host = settings.host;
  std::string error;
  s.port = s.server->bind({settings.host, settings.port, settings.read_timeout_s, kMaxViewerRequestBytes},
                          [&s](detail::HttpExchange& exchange) { s.handle(exchange); }, error);
  if (s.port <= 0) throw_bad_argument(error);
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
  s.server->listen();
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
  while (!s.server->is_running() && !s.finished) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  s.server->stop();
}

}  // namespace pointvis
