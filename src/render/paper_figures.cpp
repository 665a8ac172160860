// The paper's figure sequence (render.h, write_paper_figures): Figures 1, 4, 6, 7 and 8 for each
// model, each the visibility stages up to that figure drawn as the paper shows them.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <set>

#include "pointvis/color_map.h"
#include "pointvis/error.h"
#include "pointvis/files.h"
#include "pointvis/render.h"
#include "pointvis/report.h"

namespace pointvis {
namespace {

namespace fs = std::filesystem;

constexpr int kMaxPixelScale = 16;

struct FigureSpec {
  int number;
  const char* title;
  Stages stages;
  GapMode gaps;
  const char* caption;
};

// Stages' fields are the paper's stages 1 (back points), 2 (depth) and 3 (window).
constexpr Stages kStage1{.back_points = true, .depth = false, .window = false};
constexpr Stages kStages1And2{.back_points = true, .depth = true, .window = false};
constexpr Stages kAllStages{.back_points = true, .depth = true, .window = true};

// The paper's sequence: what each of its figures shows and which stages produce it (one row a
// figure, its caption below the settings).
const FigureSpec kFigures[] = {
    {1, "after back-point removal", kStage1, GapMode::hide,
     "After back-point removal only (section 2.4), drawn in input order without a depth test: points of "
     "hidden surfaces show through the gaps between the front points."},
    {4, "after view-point visibility", kStages1And2, GapMode::hide,
     "After back-point removal and view-point visibility (section 2.5): the nearest point of every pixel. "
     "Points behind the surface still win pixels that the front points leave empty."},
    {6, "window-hidden points marked", kAllStages, GapMode::mark,
     "Window-dependent depth (section 2.6): the points the window filter finds hidden, painted pink."},
    {7, "after the window filter", kAllStages, GapMode::hide,
     "After the window filter (section 2.6): the hidden points removed; their pixels show the background."},
    {8, "final, gaps filled", kAllStages, GapMode::fill,
     "Final image: hidden points replaced by inserted points on the front surface, with "
     "normals from four neighbours (Figure 5), shaded."},
};

/// A name safe for file names and HTML: letters, digits, '-', '_' and '.'.
std::string model_name(const std::string& path, std::set<std::string>& taken) {
  std::string stem = fs::path(path).stem().string();
  for (char& c : stem)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') c = '_';
  if (stem.empty()) stem = "model";
  std::string name = stem;
  for (int i = 2; taken.count(name); ++i) name = stem + "_" + std::to_string(i);
  taken.insert(name);
  return name;
}

/// How many image pixels one visibility pixel spans: the median point spacing seen from the camera,
/// rounded. The paper's per-pixel rules assume about one point per pixel ("assuming there is no
/// gap between points", section 2.5); a sparse model drawn one pixel per point at a large size
/// would be dust, so the figures compute visibility at that resolution and draw each point over its
/// block.
double spacing_on_screen(const PointCloud& cloud, const Bounds& box, const Camera& camera) {
  const Vec3d centre = (to_double(box.min) + to_double(box.max)) * 0.5;
  const double distance = length(eye_position(camera) - centre);
  return estimate_point_spacing(cloud.positions) * camera.fy / distance;
}

int pixel_scale_for(double spacing_px) {
  if (!(spacing_px > 1)) return 1;
  return static_cast<int>(std::min(std::round(spacing_px), static_cast<double>(kMaxPixelScale)));
}

PaperFiguresModel draw_model(const std::string& input, const PointCloud& cloud, const FiguresSettings& s,
                             std::set<std::string>& taken, const fs::path& dir) {
  PaperFiguresModel model;
  model.input = input;
  model.name = model_name(input, taken);
  model.points = cloud.size();
  const Bounds box = bounding_box(cloud.positions);
  // The cameras frame the box of the positions, so they meet them in the positions' own frame.
  PointsView points = view(cloud);
  points.origin = {};
  const Vec3d from = default_view_from(box);
  const Camera full = frame_bounds(box.min, box.max, s.width, s.height, s.fov_y_deg, from);
  const double spacing_px = spacing_on_screen(cloud, box, full);
  model.pixel_scale = s.pixel_scale > 0 ? s.pixel_scale : pixel_scale_for(spacing_px);
  // The visibility camera: the same view at 1/scale the resolution. The image camera is it with
  // the intrinsics scaled up, so each visibility pixel maps exactly onto a scale x scale block.
  const int vw = std::max(1, static_cast<int>(std::lround(static_cast<double>(s.width) / model.pixel_scale)));
  const int vh = std::max(1, static_cast<int>(std::lround(static_cast<double>(s.height) / model.pixel_scale)));
  const Camera camera = frame_bounds(box.min, box.max, vw, vh, s.fov_y_deg, from);
  const double sx = static_cast<double>(s.width) / vw, sy = static_cast<double>(s.height) / vh;
  model.visibility_camera = camera;
  model.image_camera = make_pinhole_camera(s.width, s.height, camera.fx * sx, camera.fy * sy, camera.cx * sx,
                                           camera.cy * sy, camera.world_to_camera);
  // A splat is centred where its point projects, anywhere inside its visibility pixel's block,
  // so a block-sized splat would leave slivers between neighbours; one pixel more closes them.
  // And the spacing is the median distance to the nearest neighbour, while the rows of a mesh's
  // vertices lie up to about twice that apart: a splat of two spacings spans them (the gaps of an
  // uneven sample beyond that close in the filled figure, close_holes).
  const int block = static_cast<int>(std::ceil(std::max(sx, sy)));
  const int across_gaps = static_cast<int>(std::ceil(2 * std::min(spacing_px, 32.0)));
  model.splat_size = std::max(block > 1 ? block + 1 : 1, across_gaps);
  for (const FigureSpec& spec : kFigures) {
    VisibilitySettings settings;
    settings.mode = VisibilityMode::pixel;
    settings.stages = spec.stages;
    settings.window.k = s.k;
    settings.gaps = spec.gaps;
    const VisibilityResult result = compute_visibility(camera, points, settings);
    for (const auto& w : result.warnings)
      if (std::find(model.warnings.begin(), model.warnings.end(), w) == model.warnings.end()) model.warnings.push_back(w);
    // Every figure is shaded so that surfaces read as surfaces; what changes from figure to
    // figure is which points are drawn.
    RenderSettings render;
    render.depth_test = spec.stages.depth;
    render.shading = true;
    render.splat_size = model.splat_size;
    render.splat_shape = SplatShape::square;
    // The filled figure is the finished picture: the gaps an uneven sample leaves between splats
    // close too. The others keep theirs, which show what each stage leaves.
    if (spec.gaps == GapMode::fill) render.hole_radius = hole_radius_for_splat(model.splat_size);
    PaperFigure figure{spec.number, spec.title, spec.caption, spec.stages, spec.gaps, render.depth_test,
                       model.name + "_fig" + std::to_string(spec.number) + ".png", result.stats};
    write_png((dir / figure.file).string(), render_visibility(model.image_camera, points, result, spec.gaps, render));
    model.figures.push_back(std::move(figure));
  }
  return model;
}

}  // namespace

Vec3d default_view_from(const Bounds& box) {
  const double along_x = static_cast<double>(box.max.x) - box.min.x;
  const double along_z = static_cast<double>(box.max.z) - box.min.z;
  return along_z <= along_x ? Vec3d{0.4, 0.3, 1.0} : Vec3d{1.0, 0.3, 0.4};
}

PaperFiguresReport write_paper_figures(std::span<const std::string> inputs, std::span<const PointCloud> clouds,
                                       const FiguresSettings& s, const std::string& output_dir) {
  if (inputs.size() != clouds.size())
    throw_bad_argument(std::to_string(inputs.size()) + " names for " + std::to_string(clouds.size()) + " clouds");
  if (s.width < 1 || s.height < 1 || s.width > kMaxImageSide || s.height > kMaxImageSide)
    throw_bad_argument("figures of " + std::to_string(s.width) + "x" + std::to_string(s.height) +
                       " pixels; expected sides in [1, " + std::to_string(kMaxImageSide) + "]");
  if (!(std::isfinite(s.k) && s.k > 0)) throw_bad_argument("the window filter's k must be a positive number");
  if (s.pixel_scale < 0 || s.pixel_scale > kMaxPixelScale)
    throw_bad_argument("pixel scale " + std::to_string(s.pixel_scale) + "; expected 0 (from the spacing) to " +
                       std::to_string(kMaxPixelScale));
  for (std::size_t m = 0; m < clouds.size(); ++m)
    if (clouds[m].empty()) throw_bad_input(in_file(inputs[m]), "the model has no points to draw");
  const fs::path dir(output_dir);
  PaperFiguresReport report;
  report.settings = s;
  std::set<std::string> taken;
  try {
    for (std::size_t m = 0; m < clouds.size(); ++m) report.models.push_back(draw_model(inputs[m], clouds[m], s, taken, dir));
  } catch (const std::exception& e) {
    // A record of what was drawn and what stopped it; no page, whose images would be missing.
    report.complete = false;
    report.error = e.what();
    write_file_atomic((dir / "stats.json").string(), figures_json(report));
    throw;
  }
  write_file_atomic((dir / "stats.json").string(), figures_json(report));
  // Last, so a page that exists refers to images that exist.
  write_file_atomic((dir / "index.html").string(), figures_html(report));
  return report;
}

}  // namespace pointvis
