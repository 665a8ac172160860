// The module libpointvis_http (http_backend.h): ViewerServer's socket loop over cpp-httplib
// (Debian's libcpp-httplib-dev). It passes every request to the handler and answers what the
// handler filled in; nothing here decides what a request means.
#include <httplib.h>
#include <sys/socket.h>

#include <exception>
#include <utility>

#include "viewer/http_backend.h"

namespace pointvis::detail {
namespace {

class HttplibBackend final : public HttpBackend {
 public:
  int bind(const HttpServerSettings& settings, HttpHandler handler, std::string& error) override {
    handler_ = std::move(handler);
    server_.set_payload_max_length(settings.max_request_bytes);
    // cpp-httplib's default sets SO_REUSEPORT, which lets a second server (a second `pointvis view
    // --port N`, or another user's program) bind the same port and take half the connections.
    // SO_REUSEADDR alone still allows a restart on a port in TIME_WAIT.
    server_.set_socket_options([](int sock) {
      int yes = 1;
      ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    });
    const auto read_timeout_us = static_cast<long long>(settings.read_timeout_s * 1e6);
    server_.set_read_timeout(static_cast<time_t>(read_timeout_us / 1000000), static_cast<time_t>(read_timeout_us % 1000000));
    server_.set_write_timeout(30, 0);
    server_.set_keep_alive_max_count(1000);
    auto handle = [this](const httplib::Request& req, httplib::Response& res) {
      HttpExchange exchange;
      exchange.method = req.method;
      exchange.path = req.path;
      exchange.body = req.body;
      exchange.host = req.get_header_value("Host");
      handler_(exchange);
      res.status = exchange.status;
      for (const auto& [name, value] : exchange.headers) res.set_header(name, value);
      res.set_content(std::move(exchange.response_body), exchange.content_type);
    };
    server_.Get(".*", handle);
    server_.Post(".*", handle);
    server_.Put(".*", handle);
    server_.Delete(".*", handle);
    server_.Patch(".*", handle);
    server_.Options(".*", handle);
    server_.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
      res.status = 500;
      res.set_content("internal error\n", "text/plain");
    });
    // cpp-httplib answers what it cannot parse (bad request lines, oversized headers or bodies)
    // itself, with 400 / 413 / 414; give those a body too.
    server_.set_error_handler([](const httplib::Request&, httplib::Response& res) {
      if (res.body.empty()) res.set_content("bad request (status " + std::to_string(res.status) + ")\n", "text/plain");
    });
    if (settings.port == 0) {
      const int port = server_.bind_to_any_port(settings.host);
      if (port <= 0) error = "cannot listen on " + settings.host + " (no free port, or not an address of this machine)";
      return port > 0 ? port : 0;
    }
    if (!server_.bind_to_port(settings.host, settings.port)) {
      error = "cannot listen on " + settings.host + ":" + std::to_string(settings.port) +
              " (in use, or not an address of this machine)";
      return 0;
    }
    return settings.port;
  }
  void listen() override { server_.listen_after_bind(); }
  bool is_running() const override { return server_.is_running(); }
  void stop() override { server_.stop(); }

 private:
  httplib::Server server_;
  HttpHandler handler_;
};

}  // namespace
}  // namespace pointvis::detail

extern "C" __attribute__((visibility("default"))) pointvis::detail::HttpBackend* pointvis_make_http_backend() {
  return new pointvis::detail::HttplibBackend();
}
