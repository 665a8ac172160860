// The evaluation loop (eval.h, run_eval): points, views, truth, every operator's masks, scores,
// error images and the report files.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <set>
#include <sstream>

#include "core/elapsed_ms.h"
#include "pointvis/bench.h"
#include "pointvis/error.h"
#include "pointvis/eval.h"
#include "pointvis/io.h"
#include "pointvis/pipeline.h"
#include "pointvis/report.h"
#include "pointvis/sample.h"
#include "pointvis/scan_simulation.h"

namespace pointvis {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

/// Fraction of the points kept on the sparse side with `nonuniform`: one half 10x denser (issue 3).
constexpr double kNonuniformKeepFraction = 0.1;
constexpr int kMaxImageSplat = 16;

std::string two_digits(std::size_t i) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02zu", i);
  return buf;
}

bool is_name_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' || c == '_' ||
         c == '.';
}

std::string mask_path_for(const std::string& pattern, std::size_t view) {
  std::string path = pattern;
  const std::string key = "{view}", value = std::to_string(view);
  for (auto pos = path.find(key); pos != std::string::npos; pos = path.find(key, pos + value.size()))
    path.replace(pos, key.size(), value);
  return path;
}

void check_settings(const EvalSettings& s) {
  const bool labels = !s.labels.empty();
  const int sources = int{labels} + int{!s.mesh.empty()} + int{!s.scan.empty()};
  if (sources > 1)
    throw_bad_argument("give one of a mesh (truth by ray casting), labels (truth read) or a scan case, not several");
  if (sources == 0)
    throw_bad_argument("nothing to evaluate: give a mesh, labels with the camera they were made for, or a scan case");
  if (!s.scan.empty() && !s.camera_files.empty())
    throw_bad_argument("a scan case names its own views; give it without camera files");
  if (!(std::isfinite(s.outliers) && s.outliers >= 0 && s.outliers <= 1))
    throw_bad_argument("outliers: expected a fraction in [0, 1]");
  if (!s.vertices && (s.points < 1 || s.points > kMaxEvalPoints))
    throw_bad_argument("points = " + std::to_string(s.points) + "; expected 1 to " + std::to_string(kMaxEvalPoints));
  for (const auto& [name, count] : {std::pair{"sphere views", s.sphere_views}, std::pair{"close-ups", s.close_ups}})
    if (count < 0 || count > kMaxEvalViews)
      throw_bad_argument(std::string(name) + " = " + std::to_string(count) + "; expected 0 to " +
                         std::to_string(kMaxEvalViews));
  if (!(std::isfinite(s.noise) && s.noise >= 0)) throw_bad_argument("noise: expected a fraction of the diagonal >= 0");
  if (!(std::isfinite(s.paper_k) && s.paper_k > 0)) throw_bad_argument("the window filter's k must be a positive number");
  if (s.threads < 0 || s.threads > 1024)
    throw_bad_argument("threads = " + std::to_string(s.threads) + "; expected 0 (all cores) to 1024");
  if (s.image_splat < 0 || s.image_splat > 64)
    throw_bad_argument("image_splat = " + std::to_string(s.image_splat) + "; expected 0 (from the spacing) to 64");
  if (s.write_labels && s.output_dir.empty()) throw_bad_argument("write_labels writes into the output folder; give one");
  if (labels && fs::path(s.labels).extension() != ".ply")
    throw_bad_argument("labels must name a .ply file with a 'uchar visible' vertex property; got '" + s.labels + "'");
}

void check_external(const std::vector<ExternalOperator>& external, const std::vector<NamedOperator>& builtin) {
  std::set<std::string> taken;
  for (const auto& op : builtin) taken.insert(op.name);
  for (const ExternalOperator& op : external) {
    if (op.name.empty() || op.pattern.empty())
      throw_bad_argument("an external operator needs a name and a mask file pattern");
    if (!std::all_of(op.name.begin(), op.name.end(), is_name_char))
      throw_bad_argument("the operator name '" + op.name + "' may use only letters, digits, '-', '_' and '.'");
    if (!taken.insert(op.name).second)
      throw_bad_argument("the operator name '" + op.name + "' is taken; give each operator its own name");
  }
}

void check_patterns(const std::vector<ExternalOperator>& external, std::size_t views) {
  for (const ExternalOperator& op : external)
    if (views > 1 && op.pattern.find("{view}") == std::string::npos)
      throw_bad_argument("operator " + op.name + ": '" + op.pattern + "' names one file for " + std::to_string(views) +
                         " views; put {view} where the view index goes");
}

/// The `visible` property of a labelled PLY as a mask; the property is removed from the cloud.
std::vector<std::uint8_t> take_labels(PointCloud& cloud, const std::string& path) {
  auto it = std::find_if(cloud.extra.begin(), cloud.extra.end(), [](const ScalarAttribute& a) { return a.name == "visible"; });
  if (it == cloud.extra.end())
    throw_bad_input(in_file(path), "no vertex property 'visible'; expected the ground truth as 'uchar visible' (1 = visible)");
  std::vector<std::uint8_t> truth(cloud.size());
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const double v = it->values[i];
    if (v != 0 && v != 1) {
      const ErrorLocation where = at_element(path, "vertex", static_cast<std::int64_t>(i));
      char text[32];
      std::snprintf(text, sizeof text, "%g", v);
      throw_bad_input(where, std::string("visible = ") + text + "; expected 0 or 1");
    }
    truth[i] = v == 1 ? 1 : 0;
  }
  cloud.extra.erase(it);
  return truth;
}

// A mask per view in one bit per point: the truth of every view is kept while the operators run
// over all views, so it is held at 1/8 of a byte mask.
struct PackedMask {
  std::vector<std::uint64_t> words;
  std::size_t size = 0;
  explicit PackedMask(std::span<const std::uint8_t> mask) : words((mask.size() + 63) / 64, 0), size(mask.size()) {
    for (std::size_t i = 0; i < mask.size(); ++i)
      if (mask[i]) words[i / 64] |= std::uint64_t{1} << (i % 64);
  }
  std::vector<std::uint8_t> unpack() const {
    std::vector<std::uint8_t> mask(size);
    for (std::size_t i = 0; i < size; ++i) mask[i] = (words[i / 64] >> (i % 64)) & 1;
    return mask;
  }
};

struct Points {
  PointCloud surface;  ///< exactly on the mesh: what the truth is cast at
  PointCloud cloud;    ///< what the operators see
  std::vector<std::uint8_t> labels;
  std::optional<RayCaster> caster;
  /// A scan case: its views, and per view the depth-image truth (kLabel*; empty with a mesh).
  std::vector<Camera> scan_views;
  std::vector<std::vector<std::uint8_t>> scan_labels;
  std::vector<Vec3d> sensor_positions;
  std::vector<std::uint32_t> sensor;
};

Points make_points(const EvalSettings& s, EvalReport& report, std::ostringstream& description) {
  Points p;
  EvalInput& in = report.input;
  if (!s.scan.empty()) {
    ScanCase scan = load_scan_case(s.scan);
    p.cloud = std::move(scan.points.cloud);
    p.cloud.normals.clear();
    p.surface.positions = scan.points.surface.empty() ? p.cloud.positions : std::move(scan.points.surface);
    if (scan.scene) p.caster.emplace(std::move(*scan.scene));
    p.scan_views = std::move(scan.views);
    p.scan_labels = std::move(scan.labels);
    p.sensor_positions = std::move(scan.points.sensor_positions);
    p.sensor = std::move(scan.points.sensor);
    in.scan = s.scan;
    in.normals = false;
    in.relative_tolerance = s.truth.relative_tolerance;
    if (p.caster) {
      in.diagonal = p.caster->diagonal();
      in.tolerance = s.truth.relative_tolerance * in.diagonal;
    }
    description << scan.description;
  } else if (!s.labels.empty()) {
    p.surface = read_point_cloud(s.labels);
    p.labels = take_labels(p.surface, s.labels);
    in.labels = s.labels;
    description << p.surface.size() << " points with ground-truth labels from " << s.labels << ".";
  } else {
    const Mesh mesh = read_mesh(s.mesh);
    p.caster.emplace(mesh);
    if (s.vertices) {
      p.surface = mesh_vertices_to_points(mesh);
    } else {
      SampleSettings sample;
      sample.count = s.points;
      sample.seed = s.seed;
      sample.normals = SampleNormals::face;
      p.surface = sample_mesh(mesh, sample);
    }
    if (s.nonuniform)
      p.surface = select_points(p.surface, nonuniform_subset(p.surface.positions, kNonuniformKeepFraction, s.seed));
    in.mesh = s.mesh;
    in.vertices = s.vertices;
    in.count = s.vertices ? 0 : s.points;
    in.seed = s.seed;
    in.noise = s.noise;
    in.nonuniform = s.nonuniform;
    in.normals = !s.remove_normals;
    in.relative_tolerance = s.truth.relative_tolerance;
    in.diagonal = p.caster->diagonal();
    in.tolerance = s.truth.relative_tolerance * in.diagonal;
    description << p.surface.size()
                << (s.vertices ? " mesh vertices" : " points sampled (seed " + std::to_string(s.seed) + ")");
    if (s.nonuniform) description << ", one half of the model 10x denser than the other";
    if (s.noise > 0) description << ", position noise sigma " << s.noise * 100 << " % of the diagonal";
    description << (s.remove_normals ? ", normals removed" : ", with normals")
                << "; ground truth by ray casting (tolerance " << s.truth.relative_tolerance << " of the diagonal).";
  }
  const std::string& source = !s.scan.empty() ? s.scan : s.labels.empty() ? s.mesh : s.labels;
  if (p.surface.empty()) throw_bad_input(in_file(source), "no points to evaluate");
  if (s.scan.empty()) {
    p.cloud = p.surface;
    if (s.noise > 0) add_position_noise(p.cloud.positions, s.noise * p.caster->diagonal(), s.seed);
    if (s.remove_normals) p.cloud.normals.clear();
  }
  if (s.outliers > 0) {
    if (!p.caster) throw_bad_argument("outliers need a mesh to cast their truth against");
    const std::size_t before = p.surface.size();
    const std::size_t added = add_outliers(p.surface, s.outliers, s.seed);
    // The same outliers for the operators, at their own position (noise does not move them).
    p.cloud.positions.insert(p.cloud.positions.end(), p.surface.positions.begin() + static_cast<std::ptrdiff_t>(before),
                             p.surface.positions.end());
    if (p.cloud.has_normals() || !p.surface.normals.empty()) {
      if (p.cloud.normals.empty()) p.surface.normals.resize(p.surface.positions.size());
      else p.cloud.normals.insert(p.cloud.normals.end(), p.surface.normals.begin() + static_cast<std::ptrdiff_t>(before),
                                  p.surface.normals.end());
    }
    if (!p.cloud.colors.empty()) p.cloud.colors.resize(p.cloud.positions.size(), Rgb8{128, 128, 128});
    for (ScalarAttribute& a : p.cloud.extra) a.values.resize(p.cloud.positions.size(), 0);
    if (!p.sensor.empty()) p.sensor.resize(p.cloud.positions.size(), 0);
    in.outliers = added;
    description << " " << added << " outliers added uniformly in the bounding box (their truth cast at their own position).";
  }
  in.points = p.surface.size();
  return p;
}

std::vector<EvalView> make_views(const EvalSettings& s, const Points& p, std::ostringstream& description) {
  const PointCloud& surface = p.surface;
  std::vector<EvalView> views;
  if (!s.scan.empty()) {
    for (const Camera& c : p.scan_views) {
      EvalView v;
      v.camera = c;
      v.kind = "held-out";
      v.source = s.scan;
      views.push_back(std::move(v));
    }
    if (views.empty()) throw_bad_input(in_file(s.scan), "the scan case names no views to score");
    return views;
  }
  for (const auto& path : s.camera_files)
    for (const Camera& c : read_cameras_json(path)) {
      EvalView v;
      v.camera = c;
      v.kind = "camera";
      v.source = path;
      views.push_back(std::move(v));
    }
  const bool labels = !s.labels.empty();
  if (labels && views.size() != 1)
    throw_bad_argument("the labels hold the truth of one view; the camera files hold " + std::to_string(views.size()) +
                       " cameras");
  if (!labels) {
    const Bounds box = bounding_box(surface.positions);
    for (const Camera& c : sphere_views(box, s.sphere_views, s.width, s.height, s.fov_y_deg)) {
      EvalView v;
      v.camera = c;
      v.kind = "sphere";
      views.push_back(std::move(v));
    }
    for (const Camera& c : close_up_views(box, s.close_ups, s.width, s.height, s.fov_y_deg)) {
      EvalView v;
      v.camera = c;
      v.kind = "close-up";
      views.push_back(std::move(v));
    }
  }
  if (views.empty()) throw_bad_argument("no views: give sphere views, close-ups or camera files");
  if (!labels) {
    description << " " << views.size() << " views";
    if (!s.camera_files.empty()) description << " (cameras from files first)";
    description << " at " << s.width << "x" << s.height << " where generated, fov " << s.fov_y_deg << " degrees.";
  }
  return views;
}

void add_warnings(std::vector<std::string>& to, const std::vector<std::string>& from) {
  for (const auto& w : from)
    if (std::find(to.begin(), to.end(), w) == to.end()) to.push_back(w);
}

}  // namespace

EvalReport run_eval(const EvalSettings& s, const EvalViewCallback& on_view) {
  check_settings(s);
  std::vector<NamedOperator> builtin = standard_operators(s.paper_k);
  const bool write = !s.output_dir.empty();
  const fs::path dir(s.output_dir);
  EvalReport report;
  std::ostringstream description;
  Points p = make_points(s, report, description);
  if (s.alternatives)
    for (NamedOperator& op : alternative_operators(!p.sensor.empty())) builtin.push_back(std::move(op));
  check_external(s.external, builtin);
  std::vector<EvalView> views = make_views(s, p, description);
  check_patterns(s.external, views.size());
  report.title = !s.scan.empty() ? s.scan : s.labels.empty() ? s.mesh : s.labels;
  report.description = description.str();
  for (const auto& op : builtin)
    report.operators.push_back({op.name, visibility_mode_name(op.settings.mode), op.settings, op.estimates_missing_normals, {}});
  for (const auto& op : s.external) report.operators.push_back({op.name, "external", {}, false, op.pattern});
  report.images = write && s.images;

  const PointCloud& cloud = p.cloud;
  if (write) {
    write_ply((dir / "points.ply").string(), cloud);
    std::string cameras = "[";
    for (std::size_t v = 0; v < views.size(); ++v) cameras += (v ? ",\n" : "\n") + camera_to_json(views[v].camera);
    write_file_atomic((dir / "cameras.json").string(), cameras + "\n]\n");
  }

  // The truth of every view, first, so that each operator can then run over all views at once.
  std::vector<Camera> cameras;
  for (const EvalView& v : views) cameras.push_back(v.camera);
  std::vector<PackedMask> truths;
  GroundTruthSettings truth_settings = s.truth;
  truth_settings.threads = s.threads;
  for (std::size_t v = 0; v < views.size(); ++v) {
    const auto t = Clock::now();
    const bool depth_truth = !p.scan_labels.empty();
    auto visible_labels = [](const std::vector<std::uint8_t>& labels) {
      std::vector<std::uint8_t> mask(labels.size());
      for (std::size_t i = 0; i < labels.size(); ++i) mask[i] = labels[i] == kLabelVisible;
      return mask;
    };
    truths.emplace_back(depth_truth ? visible_labels(p.scan_labels[v])
                        : p.caster  ? p.caster->visible(cameras[v], p.surface.positions, truth_settings)
                                    : std::vector<std::uint8_t>(p.labels));
    views[v].ms_ground_truth = p.caster && !depth_truth ? ms_since(t) : 0;
    views[v].operators.resize(report.operators.size());
  }

  // Error images draw each point as a square of the median nearest-neighbour distance seen from
  // the camera, so that close-ups read as surfaces rather than dust. Misses and false claims get
  // the same size: the picture's red and blue areas then stay in proportion to their counts.
  const double spacing = report.images && s.image_splat == 0 ? estimate_point_spacing(cloud.positions) : 0;
  const Bounds box = bounding_box(cloud.positions);
  const Vec3d centre = (to_double(box.min) + to_double(box.max)) * 0.5;
  for (EvalView& v : views) {
    if (!report.images) continue;
    const double on_screen = spacing * v.camera.fy / std::max(1e-12, length(eye_position(v.camera) - centre));
    v.image_splat = s.image_splat > 0 ? s.image_splat
                                      : static_cast<int>(std::clamp(std::lround(on_screen), 1L, long{kMaxImageSplat}));
  }
  const auto score = [&](std::size_t v, std::size_t o, std::span<const std::uint8_t> predicted, double ms,
                         const PointsView& points) {
    std::vector<std::uint8_t> truth = truths[v].unpack();
    EvalOperatorResult& r = views[v].operators[o];
    r.ms = ms;
    const std::string image = "view" + two_digits(v) + "_" + report.operators[o].name + ".png";
    ErrorImageSettings colours = report.image_colours;
    colours.splat_size = colours.error_splat_size = views[v].image_splat;
    if (!p.scan_labels.empty()) {
      // Depth-image truth leaves some points unscored (no depth there, or in front of what the
      // sensor saw): the scores and the image count only the others.
      const std::vector<std::uint8_t>& labels = p.scan_labels[v];
      std::vector<std::uint8_t> kept_predicted, kept_truth;
      std::vector<Vec3f> kept_positions;
      for (std::size_t i = 0; i < labels.size(); ++i)
        if (labels[i] != kLabelUnscored) {
          kept_predicted.push_back(predicted[i]);
          kept_truth.push_back(labels[i] == kLabelVisible ? 1 : 0);
          kept_positions.push_back(cloud.positions[i]);
        }
      r.scores = score_visibility(kept_predicted, kept_truth);
      r.pixels = score_pixels(views[v].camera, kept_positions, kept_predicted, kept_truth);
      if (report.images) {
        r.image = image;
        write_png((dir / r.image).string(),
                  error_image(views[v].camera, {kept_positions, {}, {}}, kept_predicted, kept_truth, colours));
      }
      return;
    }
    r.scores = score_visibility(predicted, truth);
    r.pixels = score_pixels(views[v].camera, cloud.positions, predicted, truth);
    if (report.images) {
      r.image = image;
      write_png((dir / r.image).string(), error_image(views[v].camera, points, predicted, truth, colours));
    }
  };

  // The library's operators: every view through one batch call each, views one at a time so each
  // view's time is its own, in the points' order (the scores compare masks point by point anyway).
  for (std::size_t o = 0; o < builtin.size(); ++o) {
    const NamedOperator& op = builtin[o];
    VisibleMasksSettings batch;
    batch.visibility = op.settings;
    batch.visibility.threads = s.threads;
    batch.estimate_missing_normals = op.estimates_missing_normals;
    batch.normals.orientation = op.orientation;
    batch.normals.sensor_positions = p.sensor_positions;
    batch.normals.sensor_of_point = p.sensor;
    batch.normals_follow_cloud = op.follows_cloud;
    batch.max_concurrent_views = 1;
    const VisibleMasksResult result = compute_visible_masks(view(cloud), cameras, batch, [&](const VisibleView& v) {
      score(v.index, o, v.visible, v.stats.ms_total, v.points);
      views[v.index].in_view = v.stats.points_in - v.stats.outside_view;
    });
    result.rethrow_if_failed();
    add_warnings(report.warnings, result.warnings);
    // An operator that does without estimated normals skips stage 1: the report says so.
    if (!op.estimates_missing_normals) add_warnings(report.warnings, visibility_warnings(view(cloud), op.settings));
    if (result.normals_estimated) report.ms_normal_estimate = result.ms_prepare;
  }
  if (report.ms_normal_estimate >= 0) {
    char ms[32];
    std::snprintf(ms, sizeof ms, "%.0f", report.ms_normal_estimate);
    report.description += std::string(" Normals estimated for the operators that estimate missing ones (") + ms +
                          " ms, once per operator; turned per view in its time).";
  }
  for (std::size_t e = 0; e < s.external.size(); ++e)
    for (std::size_t v = 0; v < views.size(); ++v) {
      const std::string path = mask_path_for(s.external[e].pattern, v);
      const std::vector<std::uint8_t> mask = read_mask_file(path);
      if (mask.size() != cloud.size())
        throw_bad_input(in_file(path), "the mask has " + std::to_string(mask.size()) + " lines; expected one per point, " +
                                           std::to_string(cloud.size()) + " (the points of points.ply, in order)");
      score(v, builtin.size() + e, mask, -1, view(cloud));
    }

  report.views = std::move(views);
  for (std::size_t v = 0; v < report.views.size(); ++v) {
    EvalView& view = report.views[v];
    const EvalOperatorResult& first = view.operators.front();
    view.truly_visible = first.pixels.truly_visible;
    view.density = first.pixels.density;
    view.recall_ceiling = first.pixels.recall_ceiling;
    if (s.write_labels) {
      PlyWriteOptions ply;
      const std::vector<std::uint8_t> truth = truths[v].unpack();
      ply.visible = truth;
      write_ply((dir / ("labels_" + std::to_string(v) + ".ply")).string(), cloud, ply);
      write_file_atomic((dir / ("camera_" + std::to_string(v) + ".json")).string(), camera_to_json(view.camera) + "\n");
    }
    if (on_view) on_view(report, v);
  }
  if (write) {
    write_file_atomic((dir / "eval.json").string(), eval_json(report));
    write_file_atomic((dir / "eval.md").string(), eval_markdown(report));
    // Last, so a page that exists refers to images that exist.
    write_file_atomic((dir / "index.html").string(), eval_html(report));
  }
  return report;
}

}  // namespace pointvis
