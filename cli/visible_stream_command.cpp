// `pointvis visible ... --stream` (and the automatic choice of it): masks of a cloud read in
// chunks, never held (stream.h), on one machine or over the processes of an MPI run
// (mpi_stream.h, in builds with POINTVIS_MPI). One library call; this file turns options into its
// arguments and its result into views.json and a summary line.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <ostream>
#include <thread>

#include "cli.h"
#include "progress.h"
#include "pointvis/point_stream.h"
#include "pointvis/stream.h"

#if defined(POINTVIS_HAVE_MPI)
#include "pointvis/mpi_stream.h"
#endif

namespace pointvis::cli {
namespace {

bool streamable_extension(const std::string& path) {
  const std::string ext = lower_extension(path);
  return ext == ".ply" || ext == ".las" || ext == ".xyz";
}

std::string stream_file_name(std::size_t index, MaskFileFormat format) {
  char name[32];
  std::snprintf(name, sizeof name, "view_%04zu.%s", index, format == MaskFileFormat::bits ? "bits" : "mask");
  return name;
}

std::string format_bytes(std::uint64_t bytes) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f GiB", static_cast<double>(bytes) / double(1ull << 30));
  return text;
}

// The cameras: a list (--cameras, --colmap) or one (--camera, --eye/--target: the cloud is not
// loaded, so there is nothing to frame).
NamedCameras stream_cameras(const VisibleOptions& o) {
  if (!o.cameras_path.empty() || !o.colmap_dir.empty()) return read_camera_list(o.cameras_path, o.colmap_dir);
  if (o.camera.camera_path.empty() && (o.camera.eye.empty() || o.camera.target.empty()))
    throw UsageError("with --stream the cloud is not loaded to aim at: give --camera CAM.json, or --eye and --target");
  NamedCameras c;
  c.cameras.push_back(resolve_camera(o.camera, PointCloud{}, /*allow_framing=*/false));
  c.names.emplace_back();
  return c;
}

// StreamStats under its own names, grouped by kind: the cloud's file, the spacing, the batches and
// passes, the stage timings (milliseconds), the bytes reduced.
nlohmann::json stream_to_json(const StreamStats& s) {
  const PointFileInfo& f = s.file;
  return {{"points", s.points}, {"format", point_file_format_name(f.format)}, {"has_normals", f.has_normals},
          {"origin", {f.origin.x, f.origin.y, f.origin.z}},
          {"point_spacing", s.point_spacing}, {"spacing_estimated", s.spacing_estimated},
          {"views_per_batch", s.views_per_batch}, {"batches", s.batches}, {"file_passes", s.file_passes},
          {"origin_repeated", s.origin_repeated},
          {"ms_spacing", s.ms_spacing}, {"ms_pass1", s.ms_pass1}, {"ms_reduce", s.ms_reduce},
          {"ms_pixels", s.ms_pixels}, {"ms_pass2", s.ms_pass2}, {"ms_total", s.ms_total},
          {"bytes_reduced", s.bytes_reduced}};
}

}  // namespace

std::uint64_t parse_byte_size(const std::string& option, const std::string& text) {
  std::string t = trim(text);
  double scale = 1;
  if (!t.empty()) {
    const char suffix = static_cast<char>(std::toupper(static_cast<unsigned char>(t.back())));
    const std::string units = "KMGT";
    if (const auto at = units.find(suffix); at != std::string::npos) {
      scale = std::pow(1024.0, static_cast<double>(at + 1));
      t.pop_back();
    }
  }
  double value = 0;
  if (!to_double(t, &value) || !(value > 0) || !std::isfinite(value * scale) || value * scale > 1.8e19)
    throw UsageError(option + " expects a positive size such as 4G, 512M or 1000000 (bytes); got '" + text + "'");
  return static_cast<std::uint64_t>(value * scale);
}

bool should_stream(const VisibleOptions& o, std::ostream& err) {
  if (o.stream) return true;
  if (launched_process_count() > 1) return true;  // many copies of one run share the work only streamed
  if (!streamable_extension(o.input)) return false;
  // Only a regular file is looked into: opening a FIFO (or a device) to look would take data
  // from it, or leave a writer that then sees no reader, before the read that follows opens it
  // again (test UnusableInputCli.EndlessInputBehindAPlyNameIsAnInputError hung on that). Such
  // inputs are read in memory, with the reader's own limits.
  std::error_code regular_error;
  if (!std::filesystem::is_regular_file(o.input, regular_error)) return false;
  const std::uint64_t budget = o.memory_budget.empty() ? default_memory_budget() : parse_byte_size("--memory-budget", o.memory_budget);
  PointFileInfo info;
  try {
    info = inspect_point_file(o.input);
  } catch (const Error&) {
    return false;  // the in-memory reader reports the problem in its own words
  }
  const unsigned cores = o.threads > 0 ? static_cast<unsigned>(o.threads) : std::max(1u, std::thread::hardware_concurrency());
  const std::uint64_t need = in_memory_bytes_estimate(info, cores);
  if (need <= budget) return false;
  if (!o.quiet)
    err << "pointvis: note: " << o.input << " would take about " << format_bytes(need) << " in memory, over the "
        << format_bytes(budget) << " budget: streaming it (--stream)\n";
  return true;
}

int run_visible_streamed(const VisibleOptions& o, const Stages& stages, std::ostream& out, std::ostream& err) {
  const bool many = !o.cameras_path.empty() || !o.colmap_dir.empty();
  if (!o.output.empty())
    throw UsageError("-o writes a copy of the whole cloud, which --stream does not hold; write masks (--mask, or "
                     "--cameras with --out-dir)");
  if (!o.view_count_path.empty()) throw UsageError("--view-count is not available with --stream");
  if (!many && o.mask_path.empty())
    throw UsageError("with --stream one camera writes its mask to --mask MASK.txt (and --stats STATS.json if asked)");
  if (many && o.out_dir.empty()) throw UsageError("--cameras / --colmap write one mask per view: give --out-dir DIR");
  if (many && (!o.camera.camera_path.empty() || !o.camera.eye.empty()))
    throw UsageError("--camera / --eye give one camera; --cameras and --colmap give the list, use one or the other");
  const int launched = launched_process_count();
#if !defined(POINTVIS_HAVE_MPI)
  if (launched > 1)
    throw UsageError("this pointvis was built without MPI (POINTVIS_MPI=OFF), so its " + std::to_string(launched) +
                     " copies would each compute and write everything; rebuild with -DPOINTVIS_MPI=ON");
#endif

  VisibilitySettings settings;
  settings.mode = o.mode;
  settings.stages = stages;
  settings.window.k = o.k;
  settings.surface_tolerance = o.tolerance;
  settings.point_spacing = o.point_spacing;
  settings.threads = o.threads;
  const NamedCameras cams = stream_cameras(o);
  if (cams.cameras.empty()) throw UsageError("the camera list is empty");
  for (const Camera& c : cams.cameras) validate_camera(c);

  namespace fs = std::filesystem;
  const MaskFileFormat format = !many || o.mask_format == "text" ? MaskFileFormat::text : MaskFileFormat::bits;
  if (many)
    prepare_command_outputs({{o.input, "INPUT"}, {o.cameras_path, "--cameras"}}, {{o.stats_path, "--stats"}},
                            {{o.out_dir, "--out-dir"}});
  else
    prepare_command_outputs({{o.input, "INPUT"}, {o.camera.camera_path, "--camera"}},
                            {{o.mask_path, "--mask"}, {o.stats_path, "--stats"}}, {});
  std::vector<std::string> outputs;
  if (many)
    for (std::size_t k = 0; k < cams.cameras.size(); ++k)
      outputs.push_back((fs::path(o.out_dir) / stream_file_name(k, format)).string());
  else
    outputs.push_back(o.mask_path);

  // The memory budget, less two chunks of positions and normals (and their decode buffers), is
  // what the views of one batch may hold.
  const std::uint64_t budget = o.memory_budget.empty() ? default_memory_budget() : parse_byte_size("--memory-budget", o.memory_budget);
  StreamSettings stream;
  stream.chunk_points = o.chunk_points;
  const std::uint64_t chunk_bytes = 4 * 24 * static_cast<std::uint64_t>(o.chunk_points);
  stream.view_memory = budget > chunk_bytes ? budget - chunk_bytes : 1;
  // Under mpirun each process reads its own share: their lines would overwrite one another, so a
  // distributed run reports its passes in views.json only.
  StepProgressLines steps(err, launched > 0 ? ProgressMode::off : progress_mode(o.quiet, o.progress, err));
  stream.progress = steps.callback();

  StreamStats stats;
  int rank = 0;
  nlohmann::json mpi_json;
#if defined(POINTVIS_HAVE_MPI)
  std::optional<MpiSession> session;
  if (launched > 0) {
    session.emplace();
    rank = session->rank();
    const MpiDistribution want = o.distribute == "points" ? MpiDistribution::points
                                 : o.distribute == "views" ? MpiDistribution::views
                                                           : MpiDistribution::automatic;
    MpiStreamResult r;
    try {
      r = mpi_stream_visible_mask_files(*session, o.input, cams.cameras, settings, outputs, format, stream, want);
    } catch (const Error& e) {
      // Every process fails here together (the library agrees on failures): each says why and
      // waits for the others before it exits, since mpirun stops the rest as soon as one exits
      // with an error, which cut off the message of the process that failed (test
      // MpiStream.AFailureOnOneProcessLeavesNoOutput, now and then).
      const int code = report_error(e, err);
      session->wait_for_all(std::chrono::seconds(10));
      return code;
    }
    stats = r.stats;
    mpi_json = {{"processes", r.size}, {"distribution", mpi_distribution_name(r.used)},
                {"ms_allreduce", r.ms_allreduce}, {"bytes_allreduced", r.bytes_allreduced}};
  } else {
    stats = stream_visible_mask_files(o.input, cams.cameras, settings, outputs, format, stream);
  }
#else
  stats = stream_visible_mask_files(o.input, cams.cameras, settings, outputs, format, stream);
#endif
  steps.finish();
  if (rank != 0) return kExitSuccess;  // rank 0 reports for the run

  std::vector<std::string> warnings = stats.warnings;
  if (!stats.file.has_normals && stages.back_points)
    warnings.push_back("normals are not estimated with --stream (docs/performance.md, \"Scale\", measures what that costs)");
  nlohmann::json settings_json = {{"mode", visibility_mode_name(o.mode)}, {"stages", stages_to_json(stages)}, {"k", o.k},
                                  {"tolerance", o.tolerance}, {"point_spacing", stats.point_spacing},
                                  {"threads", o.threads}};
  std::size_t visible_sum = 0;
  for (const VisibilityStats& v : stats.views) visible_sum += v.visible;
  if (many) {
    nlohmann::json views = nlohmann::json::array();
    for (std::size_t k = 0; k < cams.cameras.size(); ++k) {
      nlohmann::json v = {{"file", stream_file_name(k, format)}, {"visible", stats.views[k].visible},
                          {"camera", camera_to_json_value(cams.cameras[k])}, {"stats", stats_to_json(stats.views[k])}};
      if (!cams.names[k].empty()) v["name"] = cams.names[k];
      views.push_back(std::move(v));
    }
    nlohmann::json j;
    j["command"] = "visible";
    j["input"] = o.input;
    j["points"] = stats.points;
    j["mask_format"] = format == MaskFileFormat::bits ? "bits" : "text";
    j["mask_format_help"] = format == MaskFileFormat::bits
                                ? "ceil(points / 8) bytes; point i is bit (i % 8) of byte i / 8, least significant "
                                  "bit first: numpy.unpackbits(numpy.fromfile(f, numpy.uint8), bitorder='little')[:points]"
                                : "one line per point, 1 (visible) or 0";
    j["settings"] = settings_json;
    j["stream"] = stream_to_json(stats);
    if (!mpi_json.is_null()) j["mpi"] = mpi_json;
    j["ms_total"] = stats.ms_total;
    j["views"] = std::move(views);
    if (!warnings.empty()) j["warnings"] = warnings;
    write_json_file((fs::path(o.out_dir) / "views.json").string(), j);
    if (!o.stats_path.empty()) write_json_file(o.stats_path, j);
  } else if (!o.stats_path.empty()) {
    nlohmann::json j;
    j["command"] = "visible";
    j["input"] = o.input;
    j["points"] = stats.points;
    j["image"] = {{"width", cams.cameras[0].width}, {"height", cams.cameras[0].height}};
    j["camera"] = camera_to_json_value(cams.cameras[0]);
    j["settings"] = settings_json;
    j["stats"] = stats_to_json(stats.views[0]);
    j["stream"] = stream_to_json(stats);
    if (!mpi_json.is_null()) j["mpi"] = mpi_json;
    j["warnings"] = warnings;
    write_json_file(o.stats_path, j);
  }
  if (!o.quiet) {
    print_warnings(warnings, err);
    out << o.input << ": " << stats.points << " points streamed, " << cams.cameras.size() << " view"
        << (cams.cameras.size() == 1 ? "" : "s") << ", "
        << format_ms(static_cast<double>(visible_sum) / static_cast<double>(cams.cameras.size())) << " visible per view ("
        << visibility_mode_name(o.mode) << " mode), " << format_ms(stats.ms_total) << " ms in " << stats.file_passes
        << " passes over the file";
    if (!mpi_json.is_null()) out << " on " << mpi_json["processes"].get<int>() << " processes";
    out << (many ? "; masks in " + o.out_dir : std::string()) << "\n";
  }
  return kExitSuccess;
}

}  // namespace pointvis::cli
