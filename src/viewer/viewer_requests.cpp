// The viewer's HTTP API as a function from request to response (viewer.h), so every route and every
// malformed request is tested without a socket; viewer_server.cpp only adapts cpp-httplib to it.
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <string_view>
#include <utility>

#include <nlohmann/json.hpp>

#include "core/name_table.h"
#include "pointvis/error.h"
#include "pointvis/eval.h"
#include "pointvis/files.h"
#include "pointvis/io.h"
#include "pointvis/pipeline.h"
#include "pointvis/viewer.h"

namespace pointvis {
namespace {

ViewerResponse text_response(int status, const std::string& message) {
  ViewerResponse r;
  r.status = status;
  r.content_type = "text/plain; charset=utf-8";
  r.body = message + "\n";
  return r;
}

ViewerResponse binary_response(std::string body) {
  ViewerResponse r;
  r.body = std::move(body);
  return r;
}

template <class T>
std::string bytes_of(std::span<const T> values) {
  std::string s(values.size_bytes(), '\0');
  if (!values.empty()) std::memcpy(s.data(), values.data(), values.size_bytes());
  return s;
}

std::vector<std::string_view> path_segments(std::string_view path) {
  std::vector<std::string_view> parts;
  std::size_t start = 1;  // after the leading '/'
  while (start <= path.size()) {
    std::size_t end = path.find('/', start);
    if (end == std::string_view::npos) end = path.size();
    parts.push_back(path.substr(start, end - start));
    start = end + 1;
  }
  return parts;
}

// A decimal index without sign, leading zeros or spaces, below `limit`.
bool parse_index(std::string_view text, std::size_t limit, std::size_t* index) {
  if (text.empty() || text.size() > 12 || (text.size() > 1 && text[0] == '0')) return false;
  auto r = std::from_chars(text.data(), text.data() + text.size(), *index);
  return r.ec == std::errc() && r.ptr == text.data() + text.size() && *index < limit;
}

std::string chunk_positions(const ViewerScene& s, std::size_t b, std::size_t e) {
  return bytes_of(std::span<const Vec3f>(s.positions).subspan(b, e - b));
}

std::string chunk_colors(const ViewerScene& s, std::size_t b, std::size_t e) {
  return bytes_of(std::span<const Rgb8>(s.colors).subspan(b, e - b));
}

std::string chunk_normals(const ViewerScene& s, std::size_t b, std::size_t e) {
  std::string out(3 * (e - b), '\0');
  for (std::size_t j = b; j < e; ++j) {
    Vec3f n = s.normals[j];
    const float len = std::sqrt(n.x * n.x + n.y * n.y + n.z * n.z);
    const float f = len > 0 ? 127.0f / len : 0.0f;
    const float c[3] = {n.x * f, n.y * f, n.z * f};
    for (int k = 0; k < 3; ++k)
      out[3 * (j - b) + static_cast<std::size_t>(k)] = static_cast<char>(static_cast<std::int8_t>(std::lround(c[k])));
  }
  return out;
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The bits and the headers of a mask answer; `stats` when it was computed now (its count then
// saves a pass over the mask).
ViewerResponse mask_response(std::span<const std::uint8_t> mask, const VisibilityStats* stats,
                             std::chrono::steady_clock::time_point t0) {
  const auto t_encode = std::chrono::steady_clock::now();
  ViewerResponse r = binary_response(pack_mask_bits(mask));
  std::size_t visible = 0;
  if (stats) {
    visible = stats->visible;
  } else {
    for (std::uint8_t v : mask) visible += v != 0;
  }
  r.headers["X-Pointvis-Visible"] = std::to_string(visible);
  if (stats) r.headers["X-Pointvis-Ms"] = std::to_string(stats->ms_total);
  r.headers["X-Pointvis-Encode-Ms"] = std::to_string(ms_since(t_encode));
  r.headers["X-Pointvis-Wall-Ms"] = std::to_string(ms_since(t0));
  return r;
}

ViewerResponse not_ready(const ViewerScene& scene) {
  ViewerResponse r = text_response(503, "the cloud is still being prepared (" +
                                            std::string(scene.stage == ViewerStage::coarse ? "ordering" : "normals") +
                                            "); ask again when /api/scene says \"complete\"");
  r.headers["Retry-After"] = "1";
  return r;
}

// The words of /api/scene's "stage" (viewer.js reads them).
const char* stage_name(ViewerStage stage) {
  static constexpr std::pair<const char*, ViewerStage> kNames[] = {
      {"coarse", ViewerStage::coarse}, {"points", ViewerStage::points}, {"complete", ViewerStage::complete}};
  return name_of(stage, kNames, "complete");
}

// The scene's mask for `camera`, in progressive order, into `mask` (one entry per point):
// `pointvis visible`'s. With estimated normals through the pipeline on the estimate the scene
// kept (the per-view rules run there), in file order, then permuted; with the cloud's own
// normals (or none) the fast path on the scene's arrays directly, the pass the pipeline runs for
// one view of them (in progressive order, so two points at exactly one depth in one pixel may
// fall to the other one in pixel mode).
VisibilityStats scene_mask(const ViewerScene& scene, const Camera& camera, std::span<std::uint8_t> mask,
                           VisibilityScratch& scratch) {
  if (!scene.normals_estimate) {
    const PointsView points{scene.positions, scene.normals, {}};
    if (!scene.point_spacings) return compute_visible_mask(camera, points, scene.settings, mask, scratch);
    VisibilitySettings s = scene.settings;
    s.point_spacings = *scene.point_spacings;
    return compute_visible_mask(camera, points, s, mask, scratch);
  }
  VisibleMasksSettings s;
  s.visibility = scene.settings;
  s.normals_estimate = scene.normals_estimate.get();
  s.max_concurrent_views = 1;
  VisibilityStats stats;
  const PointsView points{scene.input_positions, scene.input_normals, {}};
  const VisibleMasksResult r = compute_visible_masks(
      points, std::span(&camera, 1), s,
      [&](const VisibleView& v) {
        for (std::size_t j = 0; j < mask.size(); ++j) mask[j] = v.visible[scene.order[j]];
        stats = v.stats;
      },
      std::span(&scratch, 1));
  r.rethrow_if_failed();
  return stats;
}

ViewerResponse camera_mask(const ViewerScene& scene, ViewerWorkspace& ws, std::size_t k) {
  const auto t0 = std::chrono::steady_clock::now();
  const ViewerCamera& c = scene.cameras[k];
  std::lock_guard lock(ws.mutex);
  ws.mask.assign(scene.positions.size(), 0);
  if (!c.mask_path.empty()) {
    // The file is in the cloud's order; the page's is progressive.
    std::vector<std::uint8_t> in_file_order;
    if (c.mask_path.size() >= 5 && c.mask_path.compare(c.mask_path.size() - 5, 5, ".bits") == 0)
      in_file_order = unpack_mask_bits(read_file_bytes(c.mask_path), scene.input_points, c.mask_path);
    else
      in_file_order = read_mask_file(c.mask_path);
    if (in_file_order.size() != scene.input_points)
      throw_bad_input(in_file(c.mask_path), "holds " + std::to_string(in_file_order.size()) +
                                                " mask entries; expected one per point (" +
                                                std::to_string(scene.input_points) + ")");
    for (std::size_t j = 0; j < ws.mask.size(); ++j) ws.mask[j] = in_file_order[scene.order[j]];
    return mask_response(ws.mask, nullptr, t0);
  }
  const VisibilityStats stats = scene_mask(scene, c.camera, ws.mask, ws.camera_scratch);
  return mask_response(ws.mask, &stats, t0);
}

ViewerResponse live_visibility(const ViewerScene& scene, ViewerWorkspace& ws, const std::string& body) {
  Camera camera;
  try {
    camera = parse_viewer_camera(body);
    validate_camera(camera);
  } catch (const Error& e) {
    return text_response(400, e.what());
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::lock_guard lock(ws.mutex);
  ws.mask.resize(scene.positions.size());
  const VisibilityStats stats = scene_mask(scene, camera, ws.mask, ws.live_scratch);
  return mask_response(ws.mask, &stats, t0);
}

ViewerResponse route(const ViewerScene& scene, ViewerWorkspace& ws, const ViewerRequest& req) {
  const std::string& path = req.path;
  if (path == "/api/visibility") {
    if (req.method != "POST") return text_response(405, "POST a camera JSON to /api/visibility");
    if (scene.stage != ViewerStage::complete) return not_ready(scene);
    return live_visibility(scene, ws, req.body);
  }
  if (req.method != "GET") return text_response(405, "only GET here (POST goes to /api/visibility)");
  if (path == "/" || path == "/index.html" || path.rfind("/api/", 0) != 0) {
    const std::string wanted = path == "/" ? "/index.html" : path;
    for (const ViewerAsset& a : viewer_assets())
      if (wanted == a.path) {
        ViewerResponse r;
        r.content_type = a.content_type;
        r.body.assign(reinterpret_cast<const char*>(a.data.data()), a.data.size());
        return r;
      }
    return text_response(404, "no such page: " + path.substr(0, 200));
  }
  if (path == "/api/scene") {
    ViewerResponse r;
    r.content_type = "application/json";
    r.body = viewer_scene_json(scene, true);
    return r;
  }
  if (path == "/api/mask") {
    if (scene.given_mask.empty()) return text_response(404, "no --mask was given");
    return mask_response(scene.given_mask, nullptr, std::chrono::steady_clock::now());
  }
  const std::vector<std::string_view> seg = path_segments(path);  // "api", ...
  std::size_t k = 0;
  if (seg.size() == 4 && seg[1] == "points") {
    if (!parse_index(seg[2], scene.chunk_begin.size() - 1, &k))
      return text_response(404, "chunk index: expected 0 .. " + std::to_string(scene.chunk_begin.size() - 1) + " exclusive");
    const std::size_t b = scene.chunk_begin[k], e = scene.chunk_begin[k + 1];
    if (seg[3] == "positions") return binary_response(chunk_positions(scene, b, e));
    if (seg[3] == "colors" && !scene.colors.empty()) return binary_response(chunk_colors(scene, b, e));
    if (seg[3] == "normals" && !scene.normals.empty()) return binary_response(chunk_normals(scene, b, e));
    return text_response(404, "attribute: expected positions" + std::string(scene.colors.empty() ? "" : ", colors") +
                                  (scene.normals.empty() ? "" : ", normals"));
  }
  if (seg.size() == 3 && seg[1] == "scalars") {
    if (!parse_index(seg[2], scene.scalars.size(), &k))
      return text_response(404, "scalar index: expected 0 .. " + std::to_string(scene.scalars.size()) + " exclusive");
    return binary_response(bytes_of(std::span<const float>(scene.scalars[k].values)));
  }
  if (seg.size() == 4 && seg[1] == "cameras" && seg[3] == "mask") {
    if (!parse_index(seg[2], scene.cameras.size(), &k))
      return text_response(404, "camera index: expected 0 .. " + std::to_string(scene.cameras.size()) + " exclusive");
    if (scene.stage != ViewerStage::complete) return not_ready(scene);
    return camera_mask(scene, ws, k);
  }
  return text_response(404, "no such route: " + path.substr(0, 200));
}

}  // namespace

Camera parse_viewer_camera(const std::string& body) {
  if (body.size() > kMaxViewerRequestBytes)
    throw_bad_input(in_file("request body"), "holds " + std::to_string(body.size()) + " bytes; expected a camera JSON of at most " +
                                                 std::to_string(kMaxViewerRequestBytes));
  Camera c;
  try {
    c = camera_from_json(body, "request body");
  } catch (const nlohmann::json::exception& e) {
    // camera_from_json lets nlohmann's out_of_range through for numbers like 1e400.
    throw_bad_input(in_file("request body"), std::string("not a camera JSON: ") + e.what());
  }
  if (c.width > kMaxLiveImageSide || c.height > kMaxLiveImageSide)
    throw_bad_input(in_file("request body"), "image " + std::to_string(c.width) + "x" + std::to_string(c.height) +
                                                 "; expected width and height of at most " +
                                                 std::to_string(kMaxLiveImageSide));
  return c;
}

ViewerResponse handle_viewer_request(const ViewerScene& scene, ViewerWorkspace& workspace, const ViewerRequest& request) {
  if (request.body.size() > kMaxViewerRequestBytes)
    return text_response(413, "request body of " + std::to_string(request.body.size()) + " bytes; at most " +
                                  std::to_string(kMaxViewerRequestBytes) + " accepted");
  try {
    return route(scene, workspace, request);
  } catch (const Error& e) {
    // The request's own faults were answered with 400 above; this is the server's input (a mask
    // file that went bad since the start), still no reason to stop serving.
    return text_response(500, e.what());
  } catch (const std::bad_alloc&) {
    return text_response(500, "out of memory");
  } catch (const std::exception& e) {
    return text_response(500, e.what());
  }
}

ViewerResponse handle_viewer_request(const ViewerSceneSlot& slot, ViewerWorkspace& workspace, const ViewerRequest& request) {
  const std::shared_ptr<const ViewerScene> scene = slot.scene();
  const std::string failure = scene && scene->stage == ViewerStage::complete ? std::string() : slot.failure();
  if (scene && failure.empty()) return handle_viewer_request(*scene, workspace, request);
  // Nothing to show yet, or the preparation failed: the page's own files still, and its scene
  // route says which.
  if (request.path.rfind("/api/", 0) != 0) return handle_viewer_request(ViewerScene{}, workspace, request);
  if (request.path == "/api/scene" && request.method == "GET") {
    ViewerResponse r;
    r.content_type = "application/json";
    nlohmann::json j = {{"stage", failure.empty() ? "reading" : "failed"}};
    if (!failure.empty()) j["error"] = failure;
    r.body = j.dump();
    return r;
  }
  if (!failure.empty()) return text_response(500, failure);
  ViewerResponse r = text_response(503, "the cloud is still being read; ask again when /api/scene says \"complete\"");
  r.headers["Retry-After"] = "1";
  return r;
}

std::string viewer_scene_json(const ViewerScene& scene, bool live_visibility) {
  using nlohmann::json;
  json j;
  j["name"] = scene.name;
  j["stage"] = stage_name(scene.stage);
  j["ms_prepared"] = scene.ms_prepared;
  j["ms_read"] = scene.ms_read;
  j["points"] = scene.input_points;
  j["chunks"] = json::array();
  for (std::size_t k = 0; k + 1 < scene.chunk_begin.size(); ++k)
    j["chunks"].push_back({{"begin", scene.chunk_begin[k]}, {"count", scene.chunk_begin[k + 1] - scene.chunk_begin[k]}});
  j["bounds"] = {{"min", {scene.bounds.min.x, scene.bounds.min.y, scene.bounds.min.z}},
                 {"max", {scene.bounds.max.x, scene.bounds.max.y, scene.bounds.max.z}}};
  if (scene.positions.empty()) j["bounds"] = {{"min", {0, 0, 0}}, {"max", {0, 0, 0}}};
  j["point_spacing"] = scene.point_spacing;
  j["up"] = {scene.up.x, scene.up.y, scene.up.z};
  j["has_colors"] = !scene.colors.empty();
  j["has_normals"] = !scene.normals.empty();
  j["normals_estimated"] = scene.normals_estimated;
  j["has_mask"] = !scene.given_mask.empty();
  j["live_visibility"] = live_visibility && scene.stage == ViewerStage::complete;
  j["max_live_side"] = kMaxLiveImageSide;
  j["scalars"] = json::array();
  for (const ViewerScalar& s : scene.scalars) j["scalars"].push_back({{"name", s.name}, {"min", s.min}, {"max", s.max}});
  // world = position + origin; the cameras below are in the positions' frame.
  j["origin"] = {scene.origin.x, scene.origin.y, scene.origin.z};
  j["cameras"] = json::array();
  for (const ViewerCamera& c : scene.cameras) {
    json cam = json::parse(camera_to_json(c.camera));
    const Vec3d eye = eye_position(c.camera);
    j["cameras"].push_back({{"name", c.name}, {"camera", cam}, {"eye", {eye.x, eye.y, eye.z}},
                            {"mask_from_file", !c.mask_path.empty()}});
  }
  return j.dump();
}

}  // namespace pointvis
