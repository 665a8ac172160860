// Loading the HTTP module (http_backend.h) from beside the running program.
#include <dlfcn.h>
#include <unistd.h>

#include <climits>
#include <mutex>
#include <stdexcept>
#include <string>

#include "viewer/http_backend.h"

namespace pointvis::detail {
namespace {

// The module's path: POINTVIS_HTTP_MODULE (set by src/viewer/CMakeLists.txt) is relative to the
// folder of the running program, which the build tree and an installed tree lay out alike
// (<build>/cli/pointvis and <build>/lib/pointvis/, <prefix>/bin/pointvis and <prefix>/lib/pointvis/).
std::string module_path() {
  char program[PATH_MAX];
  const ssize_t length = ::readlink("/proc/self/exe", program, sizeof program - 1);
  if (length <= 0) throw std::runtime_error("cannot find the running program (/proc/self/exe), so not the viewer's HTTP module beside it");
  std::string folder(program, static_cast<std::size_t>(length));
  folder.erase(folder.find_last_of('/') + 1);
  return folder + POINTVIS_HTTP_MODULE;
}

}  // namespace

std::unique_ptr<HttpBackend> load_http_backend() {
  // Loaded once and never unloaded: the backends it makes may outlive any one caller.
  static std::once_flag once;
  static MakeHttpBackend make = nullptr;
  static std::string failure;
  std::call_once(once, [] {
    const std::string path = module_path();
    void* module = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    const char* reason = module ? nullptr : ::dlerror();
    if (module) make = reinterpret_cast<MakeHttpBackend>(::dlsym(module, kMakeHttpBackendSymbol));
    if (!make)
      failure = "cannot load the viewer's HTTP module " + path + ": " +
                (reason ? reason : std::string("it has no ") + kMakeHttpBackendSymbol) +
                " (an incomplete build or installation of pointvis)";
  });
  if (!make) throw std::runtime_error(failure);
  return std::unique_ptr<HttpBackend>(make());
}

}  // namespace pointvis::detail
