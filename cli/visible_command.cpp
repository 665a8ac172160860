// `pointvis visible`: which input points a camera sees, as a PLY property, a mask file and stats;
// or, with --cameras / --colmap, which points each of many cameras sees, one mask per view.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <mutex>
#include <ostream>
#include <thread>

#include "cli.h"
#include "pointvis/eval.h"
#include "progress.h"

namespace pointvis::cli {
namespace {

constexpr const char* kNoNormalsWarning = "the cloud has no normals: back-point removal (stage 1) skipped";

VisibilitySettings settings_from(const VisibleOptions& o, const Stages& stages) {
  VisibilitySettings s;
  s.mode = o.mode;
  s.stages = stages;
  s.window.k = o.k;
  s.surface_tolerance = o.tolerance;
  s.threads = o.threads;
  return s;
}

// ---- one view -----------------------------------------------------------------------------------
int run_one_view(const VisibleOptions& o, const Stages& stages, std::ostream& out, std::ostream& err) {
  if (o.output.empty() && o.mask_path.empty() && o.stats_path.empty())
    throw UsageError("nothing to write: give at least one of -o OUT.ply, --mask MASK.txt, --stats STATS.json");
  if (!o.output.empty() && lower_extension(o.output) != ".ply")
    throw UsageError("-o must name a .ply file (the visibility is written as the PLY vertex property 'visible'); got '" +
                     o.output + "'");
  for (const auto* path : {&o.output, &o.mask_path, &o.stats_path})
    if (!path->empty()) require_output_folder(*path);

  PointCloud cloud = read_cloud_with_status(o.input, o.quiet, err);
  Camera camera = resolve_camera(o.camera, cloud, /*allow_framing=*/false);
  VisibilitySettings settings = settings_from(o, stages);
  const VisibilityNormals normals = normals_for_visibility(cloud, !o.no_estimate_normals, o.quiet, err, {&camera, 1});
  settings.point_thickness = normals.thickness;
  settings.point_spacings = normals.spacing;
  PointsView points = view(cloud);
  points.normals = normals.normals;
  std::vector<std::uint8_t> visible(cloud.size());
  VisibilityScratch scratch;
  const VisibilityStats stats = compute_visible_mask(camera, points, settings, visible, scratch);
  std::vector<std::string> warnings;
  if (stages.back_points && !points.has_normals()) warnings.push_back(kNoNormalsWarning);
  if (!o.quiet) print_warnings(warnings, err);

  if (!o.output.empty()) {
    // A cloud read back from an earlier run already carries `visible`; replace it, never duplicate it.
    std::erase_if(cloud.extra, [](const ScalarAttribute& a) { return a.name == "visible"; });
    PlyWriteOptions ply;
    ply.visible = visible;
    write_ply(o.output, cloud, ply);
  }
  if (!o.mask_path.empty()) write_mask_file(o.mask_path, visible);
  if (!o.stats_path.empty()) {
    nlohmann::json j;
    j["command"] = "visible";
    j["input"] = o.input;
    j["points"] = cloud.size();
    j["image"] = {{"width", camera.width}, {"height", camera.height}};
    j["camera"] = camera_to_json_value(camera);
    j["settings"] = {{"mode", visibility_mode_name(o.mode)}, {"stages", stages_to_json(stages)}, {"k", o.k},
                     {"tolerance", o.tolerance}, {"threads", o.threads}};
    j["stats"] = stats_to_json(stats);
    j["warnings"] = warnings;
    write_json_file(o.stats_path, j);
  }
  if (!o.quiet)
    out << o.input << ": " << cloud.size() << " points, " << stats.visible << " visible ("
        << visibility_mode_name(o.mode) << " mode), " << format_ms(stats.ms_total) << " ms\n";
  return kExitSuccess;
}

// ---- many views ---------------------------------------------------------------------------------
struct NamedCamera {
  Camera camera;
  std::string name;  ///< COLMAP image name, empty for a JSON list
};

std::vector<NamedCamera> batch_cameras(const VisibleOptions& o) {
  std::vector<NamedCamera> cameras;
  if (!o.cameras_path.empty())
    for (Camera& c : read_cameras_json(o.cameras_path)) cameras.push_back({std::move(c), {}});
  if (!o.colmap_dir.empty())
    for (ColmapImage& image : read_colmap_text(o.colmap_dir).images) cameras.push_back({std::move(image.camera), image.name});
  return cameras;
}

// Mask bytes in file order (bit i = point i, least significant bit first), from a mask in the
// spatial order: file point i is sorted point inverse[i].
std::string packed_bits(std::span<const std::uint8_t> sorted_mask, std::span<const std::uint32_t> inverse) {
  const std::size_t n = inverse.size();
  std::string bytes((n + 7) / 8, '\0');
  for (std::size_t i = 0; i < n; i += 8) {
    unsigned byte = 0;
    for (std::size_t b = 0; b < 8 && i + b < n; ++b) byte |= static_cast<unsigned>(sorted_mask[inverse[i + b]] != 0) << b;
    bytes[i / 8] = static_cast<char>(byte);
  }
  return bytes;
}

std::string view_file_name(std::size_t index, const std::string& format) {
  char name[32];
  std::snprintf(name, sizeof name, "view_%04zu.%s", index, format == "bits" ? "bits" : "mask");
  return name;
}

int run_many_views(const VisibleOptions& o, const Stages& stages, std::ostream& out, std::ostream& err) {
  if (o.out_dir.empty()) throw UsageError("--cameras / --colmap write one mask per view: give --out-dir DIR");
  if (!o.output.empty() || !o.mask_path.empty())
    throw UsageError("-o and --mask are for one camera; with --cameras / --colmap the masks go to --out-dir");
  if (!o.camera.camera_path.empty() || !o.camera.eye.empty())
    throw UsageError("--camera / --eye give one camera; --cameras and --colmap give the list, use one or the other");
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(o.out_dir, ec)) fs::create_directories(o.out_dir, ec);
  if (!fs::is_directory(o.out_dir, ec))
    throw_write_failed(o.out_dir, "cannot create the output folder" + (ec ? ": " + ec.message() : std::string()));
  if (!o.view_count_path.empty()) require_output_folder(o.view_count_path);
  if (!o.stats_path.empty()) require_output_folder(o.stats_path);

  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<NamedCamera> cameras = batch_cameras(o);
  if (cameras.empty()) throw UsageError("the camera list is empty");
  for (const NamedCamera& c : cameras) validate_camera(c.camera);
  PointCloud cloud = read_cloud_with_status(o.input, o.quiet, err);
  std::vector<Camera> all_cameras;
  for (const NamedCamera& c : cameras) all_cameras.push_back(c.camera);
  // Estimated normals: once for the cloud, in file order (as a single-view run estimates them),
  // then turned for each view alone, so a view's mask does not depend on the others.
  const bool estimate = !cloud.has_normals() && !o.no_estimate_normals && !cloud.empty();
  const CloudNormals estimated = estimate ? estimate_cloud_normals(cloud.positions) : CloudNormals{};
  if (estimate && !o.quiet) print_normals_note(estimated.degenerate, 0, err);
  VisibilitySettings settings = settings_from(o, stages);
  // The spacing is the cloud's, so it is estimated once, in file order (what a single-view run
  // estimates too, so both give the same masks).
  if (settings.mode == VisibilityMode::surface) settings.point_spacing = estimate_point_spacing(cloud.positions);

  // Loaded and reordered once for all views: neighbours in space become neighbours in memory.
  const SortedPoints sorted = sort_spatially(cloud.positions, estimate ? estimated.normals : cloud.normals);
  const CloudNormals sorted_estimate = estimate ? reorder_cloud_normals(estimated, sorted.order) : CloudNormals{};
  if (estimate) {
    settings.point_thickness = sorted_estimate.thickness;
    settings.point_spacings = sorted_estimate.spacing;
  }
  std::vector<std::uint32_t> inverse(sorted.order.size());
  for (std::size_t j = 0; j < sorted.order.size(); ++j) inverse[sorted.order[j]] = static_cast<std::uint32_t>(j);
  const PointsView points = sorted.view();
  const double ms_load = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

  // Views run in parallel, one thread each, when there are enough of them; a view's own passes
  // use the threads otherwise.
  const unsigned cores = o.threads > 0 ? static_cast<unsigned>(o.threads) : std::max(1u, std::thread::hardware_concurrency());
  const unsigned workers = static_cast<unsigned>(std::min<std::size_t>(cores, cameras.size()));
  settings.threads = workers > 1 ? 1 : static_cast<int>(cores);

  std::vector<VisibilityStats> stats(cameras.size());
  std::vector<std::vector<std::uint32_t>> counts(o.view_count_path.empty() ? 0 : workers);
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  ProgressLine progress(err, "views", cameras.size(), !o.quiet);
  auto work = [&](unsigned worker) {
    VisibilityScratch scratch;
    std::vector<std::uint8_t> mask(points.size());
    std::vector<std::uint32_t>* count = counts.empty() ? nullptr : &counts[worker];
    if (count) count->assign(points.size(), 0);
    try {
      for (std::size_t k = next++; k < cameras.size() && !failed; k = next++) {
        if (estimate) {
          const std::vector<Vec3f> turned =
              orient_for_cameras(sorted_estimate, sorted.positions, {&cameras[k].camera, 1}, settings, nullptr, &scratch);
          stats[k] = compute_visible_mask(cameras[k].camera, {points.positions, turned, {}}, settings, mask, scratch);
        } else {
          stats[k] = compute_visible_mask(cameras[k].camera, points, settings, mask, scratch);
        }
        const std::string path = (fs::path(o.out_dir) / view_file_name(k, o.mask_format)).string();
        if (o.mask_format == "bits") {
          write_file_atomic(path, packed_bits(mask, inverse));
        } else {
          std::vector<std::uint8_t> in_file_order(mask.size());
          for (std::size_t i = 0; i < mask.size(); ++i) in_file_order[i] = mask[inverse[i]];
          write_mask_file(path, in_file_order);
        }
        if (count)
          for (std::size_t j = 0; j < mask.size(); ++j) (*count)[j] += mask[j];
        progress.advance();
      }
    } catch (...) {
      std::lock_guard lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      failed = true;
    }
  };
  std::vector<std::thread> threads;
  for (unsigned w = 1; w < workers; ++w) threads.emplace_back(work, w);
  work(0);
  for (std::thread& t : threads) t.join();
  progress.finish();
  if (failure) std::rethrow_exception(failure);

  std::vector<std::uint32_t> view_count;
  if (!o.view_count_path.empty()) {
    view_count.assign(points.size(), 0);
    for (std::size_t i = 0; i < view_count.size(); ++i)
      for (const auto& c : counts) view_count[i] += c[inverse[i]];
    if (lower_extension(o.view_count_path) == ".ply") {
      ScalarAttribute a{"view_count", cameras.size() < 65536 ? ScalarType::uint16 : ScalarType::uint32, {}};
      a.values.assign(view_count.begin(), view_count.end());
      std::erase_if(cloud.extra, [](const ScalarAttribute& e) { return e.name == "view_count"; });
      cloud.extra.push_back(std::move(a));
      write_ply(o.view_count_path, cloud);
    } else {
      std::string text;
      text.reserve(view_count.size() * 3);
      for (std::uint32_t c : view_count) (text += std::to_string(c)) += '\n';
      write_file_atomic(o.view_count_path, text);
    }
  }

  const double ms_total = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  nlohmann::json views = nlohmann::json::array();
  std::size_t visible_sum = 0;
  for (std::size_t k = 0; k < cameras.size(); ++k) {
    visible_sum += stats[k].visible;
    nlohmann::json v = {{"file", view_file_name(k, o.mask_format)}, {"visible", stats[k].visible},
                        {"camera", camera_to_json_value(cameras[k].camera)}, {"stats", stats_to_json(stats[k])}};
    if (!cameras[k].name.empty()) v["name"] = cameras[k].name;
    views.push_back(std::move(v));
  }
  nlohmann::json j;
  j["command"] = "visible";
  j["input"] = o.input;
  j["points"] = cloud.size();
  j["mask_format"] = o.mask_format;
  j["mask_format_help"] = o.mask_format == "bits"
                              ? "ceil(points / 8) bytes; point i is bit (i % 8) of byte i / 8, least significant "
                                "bit first: numpy.unpackbits(numpy.fromfile(f, numpy.uint8), bitorder='little')[:points]"
                              : "one line per point, 1 (visible) or 0";
  j["settings"] = {{"mode", visibility_mode_name(o.mode)}, {"stages", stages_to_json(stages)}, {"k", o.k},
                   {"tolerance", o.tolerance}, {"point_spacing", settings.point_spacing}, {"threads", cores}};
  j["ms_load"] = ms_load;
  j["ms_total"] = ms_total;
  j["views"] = std::move(views);
  if (!points.has_normals() && stages.back_points) j["warnings"] = {kNoNormalsWarning};
  write_json_file((fs::path(o.out_dir) / "views.json").string(), j);
  if (!o.stats_path.empty()) write_json_file(o.stats_path, j);
  if (!o.quiet) {
    if (!points.has_normals() && stages.back_points) print_warnings({kNoNormalsWarning}, err);
    out << o.input << ": " << cloud.size() << " points, " << cameras.size() << " views, "
        << format_ms(static_cast<double>(visible_sum) / static_cast<double>(cameras.size())) << " visible per view ("
        << visibility_mode_name(o.mode) << " mode), " << format_ms(ms_total) << " ms in all (" << format_ms(ms_load)
        << " ms to load and reorder); masks in " << o.out_dir << "\n";
  }
  return kExitSuccess;
}

}  // namespace

int run_visible(const VisibleOptions& o, std::ostream& out, std::ostream& err) {
  if (o.tolerance_given && o.mode != VisibilityMode::surface)
    throw UsageError("--tolerance applies to --mode surface only");
  const Stages stages = parse_stages("--stages", o.stages);
  const bool many = !o.cameras_path.empty() || !o.colmap_dir.empty();
  if (!many && (!o.out_dir.empty() || !o.view_count_path.empty()))
    throw UsageError("--out-dir and --view-count go with a camera list: give --cameras CAMS.json or --colmap DIR");
  return many ? run_many_views(o, stages, out, err) : run_one_view(o, stages, out, err);
}

}  // namespace pointvis::cli
