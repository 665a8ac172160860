// The pointvis command-line tool: option structs filled by the parser (main.cpp, CLI11), one
// function per subcommand, and the small parsing/printing helpers they share. Every algorithm is a
// library call; this layer only turns text into settings and results into files and lines.
#pragma once

#include <functional>
#include <iosfwd>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "pointvis/color_map.h"
#include "pointvis/pointvis.h"
#include "pointvis/report.h"

namespace CLI {
class App;
class Validator;
class Option;
}

namespace pointvis::cli {

/// Exit codes (docs/cli.md, and the footer of `pointvis --help`).
inline constexpr int kExitSuccess = 0;
inline constexpr int kExitFailure = 1;      ///< anything unexpected
inline constexpr int kExitUsage = 2;        ///< bad, missing or contradictory options; bad_argument
inline constexpr int kExitInput = 3;        ///< Error(bad_input): unreadable or malformed input
inline constexpr int kExitOutput = 4;       ///< Error(write_failed)
/// The exit codes as the footer of `pointvis --help` and of every subcommand's --help.
inline constexpr const char* kExitCodesFooter =
    "Exit codes: 0 success; 2 usage error (bad, missing or contradictory options or values);\n"
    "3 input error (unreadable or malformed file, bad camera JSON); 4 output error (cannot write);\n"
    "1 anything else. Errors print one line: \"pointvis: error: ...\".\n";
/// Writes `e` as the one error line every command ends with ("pointvis: error: ...") to `err` and
/// returns its exit code.
int report_error(const Error& e, std::ostream& err);
/// The exit code of an Error of `kind`.
constexpr int exit_code(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::bad_argument: return kExitUsage;
    case ErrorKind::bad_input: return kExitInput;
    case ErrorKind::write_failed: return kExitOutput;
  }
  return kExitFailure;
}

/// A bad, missing or contradictory option found after CLI11 has parsed the line (exit 2).
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr int kDefaultImageSide = 1024;
/// Upper bound of the point counts held in memory (sample -n to a format other than PLY, eval -n):
/// 24 bytes a point, about 2.4 GB.
inline constexpr std::size_t kMaxSampleCount = 100'000'000;
/// Upper bound of `sample -n` to a PLY file, which is written as the points are made: the most
/// points a streamed `visible` takes (2^32 - 2, stream.h), 48 GB of xyz floats.
inline constexpr std::size_t kMaxStreamedSampleCount = 4'294'967'294;
inline constexpr double kDefaultFovDeg = 40;

/// Camera options as typed; empty strings mean "not given".
struct CameraOptions {
  std::string camera_path;  ///< --camera
  std::string eye, target, up, fov, size;
};

/// Formats read_point_cloud reads (help texts list them all).
inline constexpr const char* kCloudFormats = ".ply, .las, .pcd, .xyz, .txt, .csv, .pts, .obj";

struct RenderOptions {
  std::string input, output, stats_path;
  CameraOptions camera;
  // Many views: cameras from a JSON list or a COLMAP model, one image per view in out_dir.
  std::string cameras_path, colmap_dir, out_dir;
  std::string image_format = "png";  ///< many views: png or jpg
  int threads = 0;
  std::string memory_budget;  ///< --memory-budget (parse_byte_size); empty: default_memory_budget()
  double k = 20;
  GapMode gaps = GapMode::fill;
  std::string stages = "back_points,depth,window";
  int splat = 0;  ///< 0: screen_scale_for
  std::string color_by, mask_path, view_count_path;
  SplatShape splat_shape = SplatShape::square;
  bool no_shading = false;
  bool no_estimate_normals = false;
  std::string background = "255,255,255";
  bool quiet = false;
  bool progress = false;  ///< --progress: progress lines even where stderr is no terminal
};

struct VisibleOptions {
  std::string input, output, mask_path, stats_path, preview_path;
  // Many views (batch): cameras from a JSON list or a COLMAP model, one mask per view in out_dir.
  std::string cameras_path, colmap_dir, out_dir, view_count_path;
  std::string mask_format = "bits";  ///< batch masks: "bits" (packed) or "text" (as --mask)
  int threads = 0;                   ///< 0 = all cores
  CameraOptions camera;
  VisibilityMode mode = VisibilitySettings{}.mode;  ///< the library's default
  double k = WindowFilterSettings{}.k;
  std::string stages = "back_points,depth,window";
  double tolerance = 0;
  bool tolerance_given = false;
  bool no_estimate_normals = false;
  bool no_measure_noise = false;     ///< --no-measure-noise: a noisy cloud's normals and points as given
  std::string sensors_path;          ///< --sensors: where the scan was taken from (read_sensor_positions)
  std::string sensor_property;       ///< --sensor-property: each point's sensor id; empty: the default rule
  bool quiet = false;
  bool progress = false;             ///< --progress: progress lines even where stderr is no terminal
  // Streaming (cli/visible_stream_command.cpp, include/pointvis/stream.h).
  bool stream = false;               ///< --stream: read the cloud in chunks, never whole
  std::string memory_budget;         ///< --memory-budget (parse_byte_size); empty: default_memory_budget()
  std::size_t chunk_points = std::size_t{1} << 20;
  double point_spacing = 0;          ///< --point-spacing; 0 = estimated
  std::string distribute = "auto";   ///< --distribute under mpirun: auto, points or views
};

struct SampleOptions {
  std::string mesh, output;
  bool vertices = false;
  std::size_t count = 0;
  bool count_given = false;
  std::uint64_t seed = 1;
  SampleNormals normals = SampleNormals::face;
  bool no_normals = false;  ///< --no-normals: positions only (12 bytes a point in PLY)
  bool quiet = false;
};

struct FiguresOptions {
  std::vector<std::string> inputs;
  std::string output_dir;
  std::string size;
  double k = 20;
  int pixel_scale = 0;  ///< 0: from the point spacing
  bool quiet = false;
};

/// Each returns the exit code; failures are thrown (UsageError, pointvis::Error) and mapped in main.
int run_render(const RenderOptions& options, std::ostream& out, std::ostream& err);
int run_visible(const VisibleOptions& options, std::ostream& out, std::ostream& err);
/// `visible` over a cloud read in chunks (--stream, or chosen by should_stream).
int run_visible_streamed(const VisibleOptions& options, const Stages& stages, std::ostream& out, std::ostream& err);
/// --stream given, an MPI launch of several processes, or a .ply/.las/.xyz input whose in-memory
/// run would exceed --memory-budget (in_memory_bytes_estimate, stream.h; a note says so on `err`).
bool should_stream(const VisibleOptions& options, std::ostream& err);
/// "4G", "512M", "1.5T", "100000" (bytes; K/M/G/T are powers of 1024).
std::uint64_t parse_byte_size(const std::string& option, const std::string& text);
int run_sample(const SampleOptions& options, std::ostream& out, std::ostream& err);
/// `exe_path` locates the installed data folder when no INPUT is given.
int run_figures(const FiguresOptions& options, const std::string& exe_path, std::ostream& out,
                std::ostream& err);

/// The bundled models (dragon_res2.ply, spot.ply): beside the sources, or installed beside the
/// binary (../share/pointvis/data). Throws Error(bad_input) naming where it looked.
std::vector<std::string> bundled_models(const std::string& exe_path);

/// A subcommand of `app`, with the exit codes as its --help footer (kExitCodesFooter): every
/// subcommand is added through this.
CLI::App* add_subcommand(CLI::App& app, const std::string& name, const std::string& description);

/// Subcommands that declare their own options (normals_, eval_, colorize_command.cpp).
/// `normals` runs from its CLI11 callback during parsing and stores its exit code in `*exit_code`.
CLI::App* register_normals_command(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code);
/// `eval`, `colorize`, `bench`, `view`: when the returned subcommand was parsed, `*run` runs it
/// and returns the exit code.
using CommandRunner = std::function<int(std::ostream&, std::ostream&)>;

/// A subcommand whose options parse into one `Options` that `run_command(options, out, err)` reads
/// afterwards: adds it (add_subcommand) and sets `*run` to that call. Returns the subcommand, to
/// declare the options on, and the `Options` they fill.
template <class Options, class RunCommand>
std::pair<CLI::App*, std::shared_ptr<Options>> add_command(CLI::App& app, CommandRunner* run, const std::string& name,
                                                           const std::string& description, RunCommand run_command) {
  auto options = std::make_shared<Options>();
  *run = [options, run_command](std::ostream& out, std::ostream& err) { return run_command(*options, out, err); };
  return {add_subcommand(app, name, description), options};
}

CLI::App* register_eval_command(CLI::App& app, CommandRunner* run);
CLI::App* register_colorize_command(CLI::App& app, CommandRunner* run);
/// `bench`: `exe_path` locates the bundled dragon.
CLI::App* register_bench_command(CLI::App& app, CommandRunner* run, const std::string& exe_path);
/// `view`: the browser viewer (view_command.cpp, pointvis/viewer.h).
CLI::App* register_view_command(CLI::App& app, CommandRunner* run);

// ---- value parsing (throw UsageError naming the option and what was expected) ------------------
/// Text split at every `separator` (empty parts kept).
std::vector<std::string> split(const std::string& text, char separator);
/// Without leading and trailing blanks and tabs.
std::string trim(const std::string& s);
/// A finite number (a leading '+' allowed); false for anything else.
bool to_double(const std::string& text, double* value);
bool to_int(const std::string& text, int* value);
struct ImageSize {
  int width = 0, height = 0;
};
/// CLI11 check for a number > 0 whose message shows what was typed (CLI::PositiveNumber's shows
/// the smallest double in full).
CLI::Validator positive_number();
/// --k, the window filter's k, into *k (its default shown).
CLI::Option* add_k(CLI::App* app, double* k);
/// --no-estimate-normals into *skip: for a cloud without normals, skip back-point removal instead
/// of estimating normals (normals_for_visibility).
CLI::Option* add_no_estimate_normals(CLI::App* app, bool* skip);
CLI::Option* add_no_measure_noise(CLI::App* app, bool* skip);
/// "WxH", e.g. "1024x768".
ImageSize parse_size(const std::string& option, const std::string& text);
/// --size: when `text` is not empty, parse_size into *width and *height; else they stay.
void apply_size_option(const std::string& text, int* width, int* height);
/// "x,y,z".
Vec3d parse_vec3(const std::string& option, const std::string& text);
/// A finite number.
double parse_number(const std::string& option, const std::string& text);
/// "r,g,b", integers 0..255.
Rgb8 parse_color(const std::string& option, const std::string& text);
/// A comma-separated subset of back_points, depth, window (or "none"); window needs depth.
/// "cull", the name this option had before it took the library's (Stages::back_points), is
/// accepted for back_points.
Stages parse_stages(const std::string& option, const std::string& text);

/// The camera the options describe, in world coordinates (`--eye`, `--target` and camera files are;
/// the library meets it with the cloud's PointCloud::origin). `--camera` excludes every look-at
/// option. With --eye, the target defaults to the bounding-box centre of `cloud`. With neither and `allow_framing`, the
/// view frames the cloud's bounding box from default_view_from; without `allow_framing` a camera is
/// required.
Camera resolve_camera(const CameraOptions& options, const PointCloud& cloud, bool allow_framing);

/// prepare_outputs (files.h) for a command, before any work: outputs that are inputs or each other
/// refused, missing folders created (as mkdir -p), every location checked writable. Paths left
/// empty (options not given) are skipped.
void prepare_command_outputs(const std::vector<NamedPath>& inputs, const std::vector<NamedPath>& outputs,
                             const std::vector<NamedPath>& folders = {});

/// Lower-case extension with the dot (".ply"), empty when there is none.
std::string lower_extension(const std::string& path);

// ---- JSON and printing -------------------------------------------------------------------------
nlohmann::json stats_to_json(const VisibilityStats& stats);
nlohmann::json camera_to_json_value(const Camera& camera);
nlohmann::json stages_to_json(const Stages& stages);
/// Pretty-printed, written atomically.
void write_json_file(const std::string& path, const nlohmann::json& value);
/// Milliseconds with two decimals, for summary lines and pages.
std::string format_ms(double ms);
/// Cameras of a JSON list (--cameras) or a COLMAP model (--colmap; names = its image names),
/// checked. Throws Error(bad_input) naming the file for an empty list.
struct NamedCameras {
  std::vector<Camera> cameras;
  std::vector<std::string> names;  ///< one per camera; empty strings for a JSON list
};
NamedCameras read_camera_list(const std::string& cameras_path, const std::string& colmap_dir);

/// "pointvis: note: ..." about normals the batch estimated, unless it estimated none.
void print_normals_note(const VisibleMasksResult& result, std::ostream& err);

/// read_point_cloud, with a status line on a terminal's stderr for files of 256 MiB or more (what
/// is read, then the point count and milliseconds), unless `quiet`.
PointCloud read_cloud_with_status(const std::string& path, bool quiet, std::ostream& err);

/// "pointvis: warning: ..." per warning.
void print_warnings(const std::vector<std::string>& warnings, std::ostream& err);

/// The views whose file failed on a FileWriteQueue (its finish(), after the batch) made failed
/// views of `result`, as they are when a write fails in the view's callback itself: each listed
/// among the failures (in view order), the first failure rethrown by rethrow_if_failed() where
/// none came before.
void record_failed_writes(const std::vector<FileWriteQueue::Failure>& failed, VisibleMasksResult& result);

/// --sensors SENSORS.json and --sensor-property NAME (visible, normals): where a scan was taken
/// from, and each point's sensor.
struct ScanSensors {
  SensorPositions list;
  std::vector<std::uint32_t> of_point;  ///< per point, an index into list.positions
  std::string property;                 ///< the property they came from; empty for a single sensor
};
/// UsageError for a --sensor-property without --sensors (it names each point's sensor of that list).
void check_sensor_options(const std::string& sensors_path, const std::string& sensor_property);
/// The list of `sensors_path` (read_sensor_positions), read before the cloud so that its errors
/// come before a long read; nothing for an empty path.
ScanSensors read_scan_sensors(const std::string& sensors_path);
/// Fills held.of_point for `cloud` (read from `input`): by `property` when given, else by the
/// cloud's 'sensor' property, else by its 'point_source_id' (LAS), else, for a list of one sensor,
/// that sensor for every point. UsageError for a list of several with no property to go by;
/// sensor_of_each_point's errors for ids that name no sensor.
void assign_scan_sensors(ScanSensors& held, const PointCloud& cloud, const std::string& property, const std::string& input,
                         const std::string& sensors_path);
/// "N sensors of FILE, by each point's 'NAME'": what a note says the normals face.
std::string describe_scan_sensors(const ScanSensors& held, const std::string& sensors_path);

}  // namespace pointvis::cli
