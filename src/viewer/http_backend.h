// Internal: the HTTP socket loop behind ViewerServer, as an interface that a module of its own
// implements (http_backend_httplib.cpp, over Debian's libcpp-httplib) and that ViewerServer
// loads when a server starts (http_backend_load.cpp).
//
// Why a module: libcpp-httplib is built with OpenSSL, brotli and zlib, and loading those four
// libraries at process start cost every `pointvis` command about 7 ms of its 16 ms start-up on
// this project's machine (an empty program linked with -lcpp-httplib: 9.2 ms wall, 6.6 ms of CPU,
// against 2.0 ms and 1.4 ms for one linked with nothing), whatever the command; only `pointvis
// view` serves HTTP. Both sides are built from this tree by one compiler, so the interface is
// plain C++; the module holds no pointvis code, only the socket loop.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace pointvis::detail {

/// One request and the answer the handler fills in.
struct HttpExchange {
  std::string method, path, body;
  std::string host;  ///< the request's Host header
  int status = 200;
  std::vector<std::pair<std::string, std::string>> headers;
  std::string content_type = "text/plain";
  std::string response_body;
};
using HttpHandler = std::function<void(HttpExchange&)>;

struct HttpServerSettings {
  std::string host;
  int port = 0;  ///< 0: any free port
  double read_timeout_s = 5;
  std::size_t max_request_bytes = 0;
};

class HttpBackend {
 public:
  virtual ~HttpBackend() = default;
  /// Binds; returns the port, or 0 with `error` set. `handler` is called for every request, on
  /// the backend's threads, until stop().
  virtual int bind(const HttpServerSettings& settings, HttpHandler handler, std::string& error) = 0;
  /// Serves until stop(); returns at once where stop() came first (ViewerServer orders the two).
  virtual void listen() = 0;
  virtual bool is_running() const = 0;
  virtual void stop() = 0;
};

/// The module's one symbol (extern "C", so dlsym finds it by this name): a new backend.
using MakeHttpBackend = HttpBackend* (*)();
inline constexpr const char* kMakeHttpBackendSymbol = "pointvis_make_http_backend";

/// A backend from the module beside the running program (POINTVIS_HTTP_MODULE, relative to the
/// program's folder: the same in the build tree and in an installed tree). Throws
/// std::runtime_error naming the module's path and the loader's reason where it cannot be loaded
/// (an incomplete installation, not bad input).
std::unique_ptr<HttpBackend> load_http_backend();

}  // namespace pointvis::detail
