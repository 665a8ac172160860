// `pointvis view --export DIR` (viewer.h): the page and its data as files that open from disk.
// Every data file is the server's own answer to the same route (handle_viewer_request), so the
// static page sees exactly what the live one does, less live visibility.
#include <filesystem>
#include <set>
#include <string_view>

#include <nlohmann/json.hpp>

#include "pointvis/error.h"
#include "pointvis/files.h"
#include "pointvis/io.h"
#include "pointvis/viewer.h"

namespace pointvis {
namespace {

namespace fs = std::filesystem;

constexpr const char* kMarker = ".pointvis-export";

// Standard base64 (RFC 4648) with padding. Hand-written: a dozen lines, and no Debian package
// offers it to C++ without a far larger library.
std::string base64(std::string_view bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = static_cast<unsigned char>(bytes[i]) << 16 | static_cast<unsigned char>(bytes[i + 1]) << 8 |
                       static_cast<unsigned char>(bytes[i + 2]);
    out += kAlphabet[v >> 18];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i < bytes.size()) {
    const bool two = i + 1 < bytes.size();
    const unsigned v = static_cast<unsigned char>(bytes[i]) << 16 | (two ? static_cast<unsigned char>(bytes[i + 1]) << 8 : 0u);
    out += kAlphabet[v >> 18];
    out += kAlphabet[(v >> 12) & 63];
    out += two ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string asset_text(const std::string& path) {
  for (const ViewerAsset& a : viewer_assets())
    if (path == a.path) return {reinterpret_cast<const char*>(a.data.data()), a.data.size()};
  throw_bad_argument("export_viewer: the page asset " + path + " is not compiled in");
}

std::string replace_once(std::string text, const std::string& what, const std::string& with) {
  const auto at = text.find(what);
  if (at == std::string::npos) throw_bad_argument("export_viewer: index.html has no '" + what + "' to replace");
  return text.replace(at, what.size(), with);
}

// The page's HTML with its module and style inlined: a file:// page may not load module files.
std::string static_index_html() {
  const std::string js = asset_text("/viewer.js");
  const std::string css = asset_text("/viewer.css");
  if (js.find("</script") != std::string::npos || css.find("</style") != std::string::npos)
    throw_bad_argument("export_viewer: viewer.js or viewer.css contains a closing tag and cannot be inlined");
  std::string html = asset_text("/index.html");
  html = replace_once(html, "<link rel=\"stylesheet\" href=\"viewer.css\">", "<style>\n" + css + "</style>");
  html = replace_once(html, "<script type=\"module\" src=\"viewer.js\"></script>",
                      "<script>window.POINTVIS_STATIC = true;</script>\n<script type=\"module\">\n" + js + "</script>");
  return html;
}

}  // namespace

void export_viewer(const ViewerScene& scene, const std::string& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) throw_write_failed(dir, "exists and is not a folder");
    const bool empty = fs::directory_iterator(dir, ec) == fs::directory_iterator();
    if (!empty && !fs::exists(fs::path(dir) / kMarker, ec))
      throw_write_failed(dir, "is not empty and holds no earlier export (no " + std::string(kMarker) +
                                  "); give a new or empty folder");
  }
  fs::create_directories(fs::path(dir) / "data", ec);
  if (!fs::is_directory(fs::path(dir) / "data", ec))
    throw_write_failed(dir, "cannot create the folder" + (ec ? ": " + ec.message() : std::string()));

  ViewerWorkspace workspace;
  std::set<std::string> written;
  auto write_data = [&](const std::string& route, const std::string& key) {
    ViewerResponse r = handle_viewer_request(scene, workspace, {"GET", route, {}});
    if (r.status != 200) throw_write_failed(dir, "cannot export " + route + ": " + r.body);
    std::string file = key;
    for (char& c : file)
      if (c == '/') c = '_';
    file += ".js";
    const std::string text = "(window.POINTVIS_DATA = window.POINTVIS_DATA || {})[" + nlohmann::json(key).dump() +
                             "] = \"" + base64(r.body) + "\";\n";
    write_file_atomic((fs::path(dir) / "data" / file).string(), text);
    written.insert(file);
  };

  {
    const std::string text = "(window.POINTVIS_DATA = window.POINTVIS_DATA || {})[\"scene\"] = " +
                             nlohmann::json(viewer_scene_json(scene, false)).dump() + ";\n";
    write_file_atomic((fs::path(dir) / "data" / "scene.js").string(), text);
    written.insert("scene.js");
  }
  for (std::size_t k = 0; k + 1 < scene.chunk_begin.size(); ++k) {
    const std::string c = "points/" + std::to_string(k) + "/";
    write_data("/api/" + c + "positions", c + "positions");
    if (!scene.colors.empty()) write_data("/api/" + c + "colors", c + "colors");
    if (!scene.normals.empty()) write_data("/api/" + c + "normals", c + "normals");
  }
  for (std::size_t k = 0; k < scene.scalars.size(); ++k) write_data("/api/scalars/" + std::to_string(k), "scalars/" + std::to_string(k));
  if (!scene.given_mask.empty()) write_data("/api/mask", "mask");
  for (std::size_t k = 0; k < scene.cameras.size(); ++k)
    write_data("/api/cameras/" + std::to_string(k) + "/mask", "cameras/" + std::to_string(k) + "/mask");

  // Files of an earlier, larger export would be dead weight; only data/*.js of ours are removed.
  for (const fs::directory_entry& e : fs::directory_iterator(fs::path(dir) / "data", ec))
    if (e.path().extension() == ".js" && !written.count(e.path().filename().string())) fs::remove(e.path(), ec);
  write_file_atomic((fs::path(dir) / "index.html").string(), static_index_html());
  write_file_atomic((fs::path(dir) / kMarker).string(), std::string("written by pointvis view --export\n"));
}

}  // namespace pointvis
