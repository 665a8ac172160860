// The pointvis command-line tool: option structs filled by the parser (main.cpp, CLI11), one
// function per subcommand, and the small parsing/printing helpers they share. Every algorithm is a
// library call; this layer only turns text into settings and results into files and lines.
#pragma once

#include <functional>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pointvis/pointvis.h"

namespace CLI {
class App;
}

namespace pointvis::cli {

/// Exit codes (docs/cli.md, and the footer of `pointvis --help`).
inline constexpr int kExitSuccess = 0;
inline constexpr int kExitFailure = 1;      ///< anything unexpected
inline constexpr int kExitUsage = 2;        ///< bad, missing or contradictory options; bad_argument
inline constexpr int kExitInput = 3;        ///< Error(bad_input): unreadable or malformed input
inline constexpr int kExitOutput = 4;       ///< Error(write_failed)

/// A bad, missing or contradictory option found after CLI11 has parsed the line (exit 2).
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Where the default view looks from, towards the bounding-box centre: a side view of a y-up model
/// (the bundled dragon and Spot are y-up). It looks along whichever horizontal axis, x or z, the box
/// is thinner in, so an elongated model shows its long side, from a little above and to one side.
Vec3d default_view_from(const Bounds& box);
inline constexpr int kDefaultImageSide = 1024;
inline constexpr double kDefaultFovDeg = 40;

/// Camera options as typed; empty strings mean "not given".
struct CameraOptions {
  std::string camera_path;  ///< --camera
  std::string eye, target, up, fov, size;
};

struct RenderOptions {
  std::string input, output, stats_path;
  CameraOptions camera;
  double k = 20;
  GapMode gaps = GapMode::fill;
  std::string stages = "cull,depth,window";
  int splat = 1;
  SplatShape splat_shape = SplatShape::square;
  bool no_shading = false;
  bool no_estimate_normals = false;
  std::string background = "255,255,255";
  bool quiet = false;
};

struct VisibleOptions {
  std::string input, output, mask_path, stats_path;
  // Many views (batch): cameras from a JSON list or a COLMAP model, one mask per view in out_dir.
  std::string cameras_path, colmap_dir, out_dir, view_count_path;
  std::string mask_format = "bits";  ///< batch masks: "bits" (packed) or "text" (as --mask)
  int threads = 0;                   ///< 0 = all cores
  CameraOptions camera;
  VisibilityMode mode = VisibilityMode::surface;
  double k = 20;
  std::string stages = "cull,depth,window";
  double tolerance = 0;
  bool tolerance_given = false;
  bool no_estimate_normals = false;
  bool quiet = false;
};

struct SampleOptions {
  std::string mesh, output;
  bool vertices = false;
  std::size_t count = 0;
  bool count_given = false;
  std::uint64_t seed = 1;
  SampleNormals normals = SampleNormals::face;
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
int run_sample(const SampleOptions& options, std::ostream& out, std::ostream& err);
/// `exe_path` locates the installed data folder when no INPUT is given.
int run_figures(const FiguresOptions& options, const std::string& exe_path, std::ostream& out,
                std::ostream& err);

/// The bundled models (dragon_res2.ply, spot.ply): beside the sources, or installed beside the
/// binary (../share/pointvis/data). Throws Error(bad_input) naming where it looked.
std::vector<std::string> bundled_models(const std::string& exe_path);

/// Subcommands that declare their own options (normals_, eval_, colorize_command.cpp).
/// `normals` runs from its CLI11 callback during parsing and stores its exit code in `*exit_code`.
CLI::App* register_normals_command(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code);
/// `eval`, `colorize`: when the returned subcommand was parsed, `*run` runs it and returns the
/// exit code.
using CommandRunner = std::function<int(std::ostream&, std::ostream&)>;
CLI::App* register_eval_command(CLI::App& app, CommandRunner* run);
CLI::App* register_colorize_command(CLI::App& app, CommandRunner* run);
/// `bench`: `exe_path` locates the bundled dragon.
CLI::App* register_bench_command(CLI::App& app, CommandRunner* run, const std::string& exe_path);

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
/// "WxH", e.g. "1024x768".
ImageSize parse_size(const std::string& option, const std::string& text);
/// "x,y,z".
Vec3d parse_vec3(const std::string& option, const std::string& text);
/// A finite number.
double parse_number(const std::string& option, const std::string& text);
/// "r,g,b", integers 0..255.
Rgb8 parse_color(const std::string& option, const std::string& text);
/// A comma-separated subset of cull, depth, window (or "none"); window needs depth.
Stages parse_stages(const std::string& option, const std::string& text);

/// The camera the options describe. `--camera` excludes every look-at option. With --eye, the
/// target defaults to the bounding-box centre of `cloud`. With neither and `allow_framing`, the
/// view frames the cloud's bounding box from default_view_from; without `allow_framing` a camera is
/// required.
Camera resolve_camera(const CameraOptions& options, const PointCloud& cloud, bool allow_framing);

/// Throws Error(write_failed) unless the folder `path` would be written into exists, so a command
/// fails before its work rather than after it.
void require_output_folder(const std::string& path);

/// Lower-case extension with the dot (".ply"), empty when there is none.
std::string lower_extension(const std::string& path);

// ---- JSON and printing -------------------------------------------------------------------------
nlohmann::json stats_to_json(const VisibilityStats& stats);
nlohmann::json camera_to_json_value(const Camera& camera);
nlohmann::json stages_to_json(const Stages& stages);
std::string gap_mode_name(GapMode mode);
std::string visibility_mode_name(VisibilityMode mode);
/// Pretty-printed, written atomically.
void write_json_file(const std::string& path, const nlohmann::json& value);
/// Milliseconds with two decimals, for summary lines and pages.
std::string format_ms(double ms);
/// Normals for the visibility stages: the cloud's own, or (unless `estimate` is false) the
/// library's normals_for_visibility for these cameras (normals.h: estimated, turned patch by patch
/// to face what the cameras see; with the cloud's thickness for the tolerance), with a note on
/// `err` unless `quiet`. Empty when the cloud has none and estimation is off.
VisibilityNormals normals_for_visibility(const PointCloud& cloud, bool estimate, bool quiet, std::ostream& err,
                                         std::span<const Camera> cameras);
/// The note normals_for_visibility prints.
void print_normals_note(std::size_t degenerate, std::size_t flipped, std::ostream& err);

/// Positions and normals (may be empty) in spatial_order, with the order: sorted[j] = input[order[j]].
/// What every multi-view run reorders once.
struct SortedPoints {
  std::vector<std::uint32_t> order;
  std::vector<Vec3f> positions, normals;
  PointsView view() const { return {positions, normals, {}}; }
};
SortedPoints sort_spatially(std::span<const Vec3f> positions, std::span<const Vec3f> normals);

/// read_point_cloud, with a status line on a terminal's stderr for files of 256 MiB or more (what
/// is read, then the point count and milliseconds), unless `quiet`.
PointCloud read_cloud_with_status(const std::string& path, bool quiet, std::ostream& err);

/// "pointvis: warning: ..." per warning.
void print_warnings(const std::vector<std::string>& warnings, std::ostream& err);

/// Draws a visibility result the way the paper's figures show it: the visible points; in fill mode
/// also the inserted points; in mark mode also the window-hidden points, painted mark_color.
/// `settings.depth_test` is the caller's (off reproduces Figure 1's painter's order).
Image render_visibility(const Camera& camera, const PointCloud& cloud, const VisibilityResult& result,
                        GapMode gaps, const RenderSettings& settings);

}  // namespace pointvis::cli
