// The viewer's scene (viewer.h): the files of `pointvis view` read once and put in progressive order.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>

#include <nlohmann/json.hpp>

#include "core/gather.h"
#include "pipeline/given_cloud.h"
#include "pointvis/colmap.h"
#include "pointvis/error.h"
#include "pointvis/eval.h"
#include "pointvis/files.h"
#include "pointvis/io.h"
#include "pointvis/pipeline.h"
#include "pointvis/point_stream.h"
#include "pointvis/viewer.h"

namespace pointvis {
namespace {

namespace fs = std::filesystem;

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string lower_extension(const std::string& path) { return lower(fs::path(path).extension().string()); }

Vec3d parse_up(const std::string& up, const std::string& cloud_path) {
  const std::string u = lower(up);
  if (u == "auto") {
    const std::string ext = lower_extension(cloud_path);
    return ext == ".las" || ext == ".laz" ? Vec3d{0, 0, 1} : Vec3d{0, 1, 0};
  }
  const double sign = !u.empty() && u[0] == '-' ? -1.0 : 1.0;
  const std::string axis = !u.empty() && (u[0] == '-' || u[0] == '+') ? u.substr(1) : u;
  if (axis == "x") return {sign, 0, 0};
  if (axis == "y") return {0, sign, 0};
  if (axis == "z") return {0, 0, sign};
  throw_bad_argument("up axis '" + up + "': expected auto, x, y, z, -x, -y or -z");
}

std::vector<std::uint8_t> read_any_mask(const std::string& path, std::size_t points) {
  if (lower_extension(path) == ".bits") return unpack_mask_bits(read_file_bytes(path), points, path);
  std::vector<std::uint8_t> mask = read_mask_file(path);
  if (mask.size() != points)
    throw_bad_input(in_file(path), "holds " + std::to_string(mask.size()) + " mask lines; expected one per point (" +
                                       std::to_string(points) + ")");
  return mask;
}

std::vector<std::uint32_t> read_view_count(const std::string& path, std::size_t points) {
  std::vector<std::uint32_t> counts;
  if (lower_extension(path) == ".ply") {
    PointCloud c = read_point_cloud(path);
    auto it = std::find_if(c.extra.begin(), c.extra.end(), [](const ScalarAttribute& a) { return a.name == "view_count"; });
    if (it == c.extra.end())
      throw_bad_input(in_file(path), "has no vertex property 'view_count'; expected the PLY `pointvis visible --view-count` writes");
    for (double v : it->values) counts.push_back(static_cast<std::uint32_t>(std::max(0.0, v)));
  } else {
    const std::vector<std::byte> bytes = read_file_bytes(path);
    const char* p = reinterpret_cast<const char*>(bytes.data());
    const char* end = p + bytes.size();
    std::int64_t line = 0;
    while (p < end) {
      ++line;
      const char* eol = std::find(p, end, '\n');
      const char* b = p;
      const char* e = eol;
      while (b < e && (*b == ' ' || *b == '\t')) ++b;
      while (e > b && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r')) --e;
      p = eol < end ? eol + 1 : end;
      if (b == e) continue;
      std::uint32_t v = 0;
      auto r = std::from_chars(b, e, v);
      if (r.ec != std::errc() || r.ptr != e) {
        ErrorLocation w = in_file(path);
        w.line = line;
        throw_bad_input(w, "'" + std::string(b, std::min<std::size_t>(20, static_cast<std::size_t>(e - b))) +
                               "' is not a view count; expected a non-negative integer");
      }
      counts.push_back(v);
    }
  }
  if (counts.size() != points)
    throw_bad_input(in_file(path), "holds " + std::to_string(counts.size()) + " view counts; expected one per point (" +
                                       std::to_string(points) + ")");
  return counts;
}

// `pointvis visible --out-dir DIR`'s views.json: the cameras and the mask file of each view.
std::vector<ViewerCamera> read_masks_dir(const std::string& dir) {
  const std::string index = (fs::path(dir) / "views.json").string();
  const std::vector<std::byte> bytes = read_file_bytes(index);
  nlohmann::json j = nlohmann::json::parse(reinterpret_cast<const char*>(bytes.data()),
                                           reinterpret_cast<const char*>(bytes.data()) + bytes.size(), nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("views") || !j["views"].is_array())
    throw_bad_input(in_file(index), "expected the views.json `pointvis visible --out-dir` writes (an object with \"views\")");
  std::vector<ViewerCamera> cameras;
  for (std::size_t k = 0; k < j["views"].size(); ++k) {
    const nlohmann::json& v = j["views"][k];
    const ErrorLocation where = at_element(index, "view", static_cast<std::int64_t>(k));
    if (!v.is_object() || !v.contains("file") || !v["file"].is_string() || !v.contains("camera"))
      throw_bad_input(where, "expected {\"file\": NAME, \"camera\": {...}}");
    const std::string file = v["file"].get<std::string>();
    // Only a plain file name inside DIR: views.json must not lead the server elsewhere.
    if (file.empty() || file.find('/') != std::string::npos || file.find('\\') != std::string::npos || file[0] == '.')
      throw_bad_input(where, "file '" + file + "' is not a plain file name inside " + dir);
    ViewerCamera c;
    c.camera = camera_from_json(v["camera"].dump(), index + " view " + std::to_string(k));
    c.name = v.contains("name") && v["name"].is_string() ? v["name"].get<std::string>() : "camera " + std::to_string(k);
    c.mask_path = (fs::path(dir) / file).string();
    std::error_code ec;
    if (!fs::is_regular_file(c.mask_path, ec)) throw_bad_input(where, "mask file " + c.mask_path + " is missing");
    cameras.push_back(std::move(c));
  }
  return cameras;
}

ViewerScalar make_scalar(std::string name, std::span<const double> input_values, std::span<const std::uint32_t> order) {
  ViewerScalar s;
  s.name = std::move(name);
  s.values.resize(order.size());
  bool any = false;
  for (std::size_t j = 0; j < order.size(); ++j) {
    const double v = input_values[order[j]];
    s.values[j] = static_cast<float>(v);
    if (!std::isfinite(v)) continue;
    s.min = any ? std::min(s.min, v) : v;
    s.max = any ? std::max(s.max, v) : v;
    any = true;
  }
  return s;
}

// The files of `pointvis view`, read; the cameras first (cheap, and a bad camera file fails
// before the cloud is read).
struct ViewerInputs {
  PointCloud cloud;
  std::vector<ViewerCamera> cameras;
  std::vector<std::uint8_t> mask;
  std::vector<std::uint32_t> counts;
};

std::vector<ViewerCamera> read_viewer_cameras(const ViewerSources& sources) {
  std::vector<ViewerCamera> cameras;
  if (!sources.cameras_path.empty()) {
    std::vector<Camera> list = read_cameras_json(sources.cameras_path);
    for (std::size_t k = 0; k < list.size(); ++k) cameras.push_back({"camera " + std::to_string(k), list[k], {}});
  }
  if (!sources.colmap_dir.empty())
    for (ColmapImage& image : read_colmap_text(sources.colmap_dir).images)
      cameras.push_back({image.name, std::move(image.camera), {}});
  if (!sources.masks_dir.empty()) {
    std::vector<ViewerCamera> views = read_masks_dir(sources.masks_dir);
    if (cameras.empty()) {
      cameras = std::move(views);
    } else {
      if (views.size() != cameras.size())
        throw_bad_input(in_file((fs::path(sources.masks_dir) / "views.json").string()),
                        "lists " + std::to_string(views.size()) + " views; expected one per camera given (" +
                            std::to_string(cameras.size()) + ")");
      for (std::size_t k = 0; k < views.size(); ++k) cameras[k].mask_path = views[k].mask_path;
    }
  }
  return cameras;
}

ViewerInputs read_viewer_inputs(const ViewerSources& sources, std::vector<ViewerCamera> cameras) {
  ViewerInputs in;
  in.cameras = std::move(cameras);
  in.cloud = read_point_cloud(sources.cloud_path);
  if (!sources.mask_path.empty()) in.mask = read_any_mask(sources.mask_path, in.cloud.size());
  if (!sources.view_count_path.empty()) in.counts = read_view_count(sources.view_count_path, in.cloud.size());
  return in;
}

// What every stage of a scene starts from: its name, size, axes and frame, and the cameras, which
// are in world coordinates (camera files), moved into the positions' frame (world = position +
// origin): the scene, and the page with it, works in that frame.
ViewerScene scene_base(const ViewerSources& sources, std::size_t points, Vec3d origin, std::vector<ViewerCamera> cameras) {
  for (const ViewerCamera& c : cameras) validate_camera(c.camera);
  PointsView frame;
  frame.origin = origin;
  for (ViewerCamera& c : cameras) c.camera = in_local_frame(c.camera, frame).camera;
  ViewerScene scene;
  scene.name = sources.cloud_path.empty() ? "cloud" : fs::path(sources.cloud_path).filename().string();
  scene.input_points = points;
  scene.up = parse_up(sources.up, sources.cloud_path);
  scene.origin = origin;
  scene.settings.mode = VisibilityMode::surface;
  scene.settings.threads = sources.threads;
  scene.cameras = std::move(cameras);
  return scene;
}

// The coarse stage's spacing, for the splats only until the whole cloud's estimate: level 0's own,
// scaled to the whole cloud's density on a surface (spacing ~ 1 / sqrt(points)).
double coarse_spacing(std::span<const Vec3f> level, std::size_t points) {
  return estimate_point_spacing(level) * std::sqrt(static_cast<double>(level.size()) / static_cast<double>(points));
}

}  // namespace

ViewerScene make_viewer_scene(const PointCloud& cloud, std::vector<ViewerCamera> cameras,
                              std::span<const std::uint8_t> given_mask, std::span<const std::uint32_t> view_count,
                              const ViewerSources& sources, const std::function<void(const ViewerScene&)>& on_stage) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto ms_since_start = [t0] {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  };
  validate_point_cloud(view(cloud), sources.cloud_path.empty() ? "<cloud>" : sources.cloud_path);
  const std::size_t n = cloud.size();
  if (!given_mask.empty() && given_mask.size() != n)
    throw_bad_argument("make_viewer_scene: the mask has " + std::to_string(given_mask.size()) + " entries for " +
                       std::to_string(n) + " points");
  if (!view_count.empty() && view_count.size() != n)
    throw_bad_argument("make_viewer_scene: the view count has " + std::to_string(view_count.size()) + " entries for " +
                       std::to_string(n) + " points");
  ViewerScene scene = scene_base(sources, n, cloud.origin, std::move(cameras));
  scene.bounds = bounding_box(cloud.positions);

  if (on_stage) {
    // Level 0 alone, which costs a sort of its own points only: what the page draws first.
    scene.stage = ViewerStage::coarse;
    scene.order = progressive_first_level(cloud.positions, sources.first_level_points);
    scene.chunk_begin = {0, scene.order.size()};
    scene.positions = detail::gathered(cloud.positions, scene.order);
    if (cloud.has_colors()) scene.colors = detail::gathered(cloud.colors, scene.order);
    scene.point_spacing = coarse_spacing(scene.positions, n);
    scene.ms_prepared = ms_since_start();
    on_stage(scene);
  }
  // In file order, as `pointvis visible` estimates it, so both compute the same masks.
  scene.point_spacing = estimate_point_spacing(cloud.positions);
  scene.settings.point_spacing = scene.point_spacing;

  ProgressiveOrder progressive = progressive_order(cloud.positions, sources.first_level_points);
  scene.order = std::move(progressive.order);
  scene.chunk_begin.clear();
  for (std::size_t l = 0; l + 1 < progressive.level_begin.size(); ++l)
    for (std::size_t b = progressive.level_begin[l]; b < progressive.level_begin[l + 1]; b += kMaxChunkPoints)
      scene.chunk_begin.push_back(b);
  scene.chunk_begin.push_back(n);
  const std::span<const std::uint32_t> order = scene.order;
  scene.positions = detail::gathered(cloud.positions, order);
  if (cloud.has_colors()) scene.colors = detail::gathered(cloud.colors, order);
  for (const ScalarAttribute& a : cloud.extra) scene.scalars.push_back(make_scalar(a.name, a.values, order));
  if (!view_count.empty()) {
    std::vector<double> v(view_count.begin(), view_count.end());
    scene.scalars.push_back(make_scalar("view count", v, order));
  }
  if (!given_mask.empty()) {
    scene.given_mask.resize(n);
    for (std::size_t j = 0; j < n; ++j) scene.given_mask[j] = given_mask[order[j]] != 0;
  }

  const bool will_estimate = cloud.normals.empty() && sources.estimate_normals && n > 0;
  if (on_stage && will_estimate) {
    scene.stage = ViewerStage::points;
    scene.ms_prepared = ms_since_start();
    on_stage(scene);
  }

  // Normals as `pointvis visible` chooses them: the library's policy, on the points in file order.
  std::vector<Camera> views;
  for (const ViewerCamera& c : scene.cameras) views.push_back(c.camera);
  const VisibilityNormals normals = normals_for_visibility(cloud.positions, cloud.normals, will_estimate, views);
  if (normals.was_estimated()) {
    scene.normals_estimated = true;
    scene.notes.push_back("the cloud has no normals; estimated them from the 16 nearest neighbours" +
                          (normals.turned ? ", " + std::to_string(normals.turned) + " turned to face the cameras"
                                          : std::string()));
  } else if (normals.normals.empty()) {
    scene.notes.push_back("the cloud has no normals: live visibility skips back-point removal, shading is EDL only");
  }
  if (!normals.normals.empty()) scene.normals = detail::gathered(normals.normals, order);
  std::shared_ptr<const CloudNormals> measures = normals.cloud;
  if (!normals.was_estimated() && !cloud.normals.empty()) {
    // What `pointvis visible` measures of a cloud with normals, on the file's order: a noisy
    // cloud as one without normals, else, where unevenly sampled, a spacing per point.
    detail::GivenCloudMeasures given =
        detail::measure_given_cloud(cloud.positions, cloud.normals, scene.settings.point_spacing, VisibilityNormalsSettings{},
                                    true, sources.measure_noise, sources.threads);
    if (given.noisy) {
      measures = std::move(given.noisy);
      scene.input_normals.assign(cloud.normals.begin(), cloud.normals.end());
      scene.notes.push_back("the cloud is noisy: live visibility measures its thickness and surface as for a cloud "
                            "without normals, and keeps its normals for back-point removal");
    } else if (!given.spacings.empty()) {
      scene.point_spacings = std::make_shared<const std::vector<float>>(detail::gathered(given.spacings, order));
    }
  }
  if (measures) {
    scene.normals_estimate = measures;
    scene.input_positions.assign(cloud.positions.begin(), cloud.positions.end());
    // A noisy cloud's views run on its moved positions, and `pointvis visible` estimates the
    // spacing over those: so do the scene's masks.
    if (!measures->positions.empty()) scene.settings.point_spacing = estimate_point_spacing(measures->positions);
  }
  scene.stage = ViewerStage::complete;
  scene.ms_prepared = ms_since_start();
  return scene;
}

std::optional<ViewerScene> coarse_viewer_scene_from_file(const ViewerSources& sources,
                                                         std::vector<ViewerCamera> cameras) {
  const auto t0 = std::chrono::steady_clock::now();
  // Below this stride the sample touches most of the file's pages anyway: the whole read is as quick.
  constexpr std::uint64_t kMinStride = 16;
  first_level_stride(0, sources.first_level_points);  // throws for 0, before the file is opened
  try {
    PointChunkReader reader(sources.cloud_path);
    const PointFileInfo& info = reader.info();
    const std::uint64_t n = info.point_count;
    if (info.record_size == 0 || !info.count_known || n >= std::numeric_limits<std::uint32_t>::max()) return std::nullopt;
    // The points progressive_first_level picks: every stride-th of the file.
    const std::uint64_t stride = first_level_stride(static_cast<std::size_t>(n), sources.first_level_points);
    if (stride < kMinStride) return std::nullopt;
    const std::uint64_t m = (n + stride - 1) / stride;
    std::vector<Vec3f> sample;
    sample.reserve(m);
    PointChunk chunk;
    // Picks less than a few pages apart: blocks of whole strides, read in order (a few large
    // reads beat a system call per pick); farther apart, one record per read.
    constexpr std::uint64_t kPicksApartForSingleReads = 8192;  // bytes
    if (stride * info.record_size < kPicksApartForSingleReads) {
      const std::size_t block = static_cast<std::size_t>(stride) * 4096;
      while (reader.next(chunk, block))
        for (std::size_t i = 0; i < chunk.size(); i += static_cast<std::size_t>(stride)) sample.push_back(chunk.positions[i]);
    } else {
      for (std::uint64_t k = 0; k < m; ++k) {
        reader.select(k * stride, k * stride + 1);
        if (!reader.next(chunk, 1)) return std::nullopt;
        sample.push_back(chunk.positions[0]);
      }
    }
    if (sample.size() != m) return std::nullopt;

    ViewerScene scene = scene_base(sources, static_cast<std::size_t>(n), info.origin, std::move(cameras));
    scene.stage = ViewerStage::coarse;
    // progressive_first_level's order: the Morton order of the picked points among themselves.
    const std::vector<std::uint32_t> morton = spatial_order(sample);
    scene.order.resize(morton.size());
    scene.positions.resize(morton.size());
    for (std::size_t j = 0; j < morton.size(); ++j) {
      scene.order[j] = static_cast<std::uint32_t>(morton[j] * stride);
      scene.positions[j] = sample[morton[j]];
    }
    scene.chunk_begin = {0, scene.order.size()};
    scene.bounds = bounding_box(scene.positions);
    scene.point_spacing = coarse_spacing(scene.positions, static_cast<std::size_t>(n));
    scene.ms_prepared = scene.ms_read =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return scene;
  } catch (const Error&) {
    return std::nullopt;  // the whole read says what is wrong with the file
  }
}

void load_viewer_scene_in_steps(const ViewerSources& sources, ViewerSceneSlot& slot) {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<ViewerCamera> cameras = read_viewer_cameras(sources);
  // A large file with fixed-size records shows its coarse level before it is read whole.
  if (std::optional<ViewerScene> coarse = coarse_viewer_scene_from_file(sources, cameras))
    slot.publish(std::make_shared<const ViewerScene>(std::move(*coarse)));
  ViewerInputs in = read_viewer_inputs(sources, std::move(cameras));
  const double ms_read = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ViewerScene scene = make_viewer_scene(in.cloud, std::move(in.cameras), in.mask, in.counts, sources,
                                        [&](const ViewerScene& stage) {
                                          auto snapshot = std::make_shared<ViewerScene>(stage);
                                          snapshot->ms_prepared += ms_read;
                                          snapshot->ms_read = ms_read;
                                          slot.publish(std::move(snapshot));
                                        });
  scene.ms_prepared += ms_read;
  scene.ms_read = ms_read;
  slot.publish(std::make_shared<const ViewerScene>(std::move(scene)));
}

std::shared_ptr<const ViewerScene> ViewerSceneSlot::scene() const {
  std::lock_guard lock(mutex_);
  return scene_;
}

void ViewerSceneSlot::publish(std::shared_ptr<const ViewerScene> scene) {
  std::lock_guard lock(mutex_);
  scene_ = std::move(scene);
}

void ViewerSceneSlot::fail(std::string message) {
  std::lock_guard lock(mutex_);
  failure_ = std::move(message);
}

std::string ViewerSceneSlot::failure() const {
  std::lock_guard lock(mutex_);
  return failure_;
}

ViewerScene load_viewer_scene(const ViewerSources& sources) {
  ViewerInputs in = read_viewer_inputs(sources, read_viewer_cameras(sources));
  return make_viewer_scene(in.cloud, std::move(in.cameras), in.mask, in.counts, sources);
}

}  // namespace pointvis
