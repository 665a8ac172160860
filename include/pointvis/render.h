// Rendering points into an image (paper Figure 8): each visible point is drawn as a 1-pixel
// point or an N x N square / disk splat, with a depth test, shaded from its normal.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "pointvis/camera.h"
#include "pointvis/point_cloud.h"
#include "pointvis/visibility.h"

namespace pointvis {

/// 8-bit RGB, row-major, top row first, 3 bytes per pixel.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;
  Rgb8 at(int x, int y) const {
    auto i = (static_cast<std::size_t>(y) * width + x) * 3;
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
  }
};

enum class SplatShape { square, disk };

struct Light {
  bool headlight = true;       ///< light at the eye: direction to light = direction to the eye
  Vec3d direction{0, 0, 1};    ///< world direction towards the light, when not a headlight
  double intensity = 1.0;
};

/// Lambert + Blinn-Phong: colour = base * (ambient + diffuse * max(0, N.L)) * intensity
///                                + specular * max(0, N.H)^shininess * intensity * 255.
/// Normals are taken facing the viewer (two-sided lighting).
struct Material {
  double ambient = 0.25;
  double diffuse = 0.75;
  double specular = 0.25;
  double shininess = 32;
  Rgb8 base_color{205, 190, 160};  ///< used when the cloud has no colours
};

struct RenderSettings {
  Rgb8 background{255, 255, 255};
  int splat_size = 1;              ///< pixels across; 1 = one pixel per point
  SplatShape splat_shape = SplatShape::square;
  bool shading = true;             ///< false: flat base/point colour
  /// false: no depth test, points drawn in input order, later over earlier (the paper's Figure 1,
  /// which shows what shines through gaps).
  bool depth_test = true;
  Light light;
  Material material;
  Rgb8 mark_color{255, 64, 200};   ///< colour of marked points (the paper's pink, Figure 6)
  /// render_visibility: after drawing, close_holes(frame, hole_radius); 0 = none.
  int hole_radius = 0;
};

/// A colour image with its depth buffer, so several point sets can be drawn into one picture.
struct Framebuffer {
  Image color;
  std::vector<float> depth;  ///< camera z per pixel, +infinity where nothing was drawn
};

/// Throws Error(bad_argument) for a bad camera.
Framebuffer make_framebuffer(const Camera& camera, Rgb8 background);

/// Draws the points whose `mask` entry is set (all when empty). Points whose `marked` entry is set
/// are painted `mark_color`, unshaded. Throws Error(bad_argument) for splat_size outside [1, 64]
/// or a framebuffer that does not match the camera.
void draw_points(Framebuffer& target, const Camera& camera, const PointsView& points,
                 std::span<const std::uint8_t> mask, const RenderSettings& settings,
                 std::span<const std::uint8_t> marked = {});

inline constexpr int kMaxHoleRadius = 64;

/// Closes the holes of a splatted surface: every pixel nothing was drawn on that has drawn pixels
/// within `radius` (Chebyshev distance) in each of its four quadrants takes the colour and depth of
/// its nearest drawn pixel (the paper's test for an inserted point, section 2.6, on the picture),
/// unless the nearest drawn pixels of its four sides lie at depths more than 5 % apart (two
/// surfaces: the gap between them may be real). The gaps an uneven sample leaves between splats
/// close; a silhouette does not grow, since beyond it one side is empty. Decided on the picture as
/// drawn (a filled pixel encloses nothing). 0 does nothing. Throws Error(bad_argument) for a
/// radius outside [0, kMaxHoleRadius] or a framebuffer whose depth and colour do not match.
void close_holes(Framebuffer& frame, int radius);

/// make_framebuffer + draw_points.
Image render_points(const Camera& camera, const PointsView& points,
                    std::span<const std::uint8_t> mask, const RenderSettings& settings = {},
                    std::span<const std::uint8_t> marked = {});

/// A visibility result drawn the way the paper's figures show it: the points `result.visible` marks;
/// with GapMode::fill also the inserted points; with GapMode::mark also the window-hidden points,
/// painted `settings.mark_color` (drawn last, with the depth test: they won their pixels in the depth
/// buffer, so they show exactly where the filter removed them, paper Figure 6). `points` are the
/// points the result was computed for (their normals shade them). `settings.depth_test` is the
/// caller's (off reproduces Figure 1's painter's order). Throws as draw_points does, and
/// Error(bad_argument) for a result of another size than `points`.
Image render_visibility(const Camera& camera, const PointsView& points, const VisibilityResult& result, GapMode gaps,
                        const RenderSettings& settings);

// ---- The paper's figure sequence (`pointvis figures`) --------------------------------------------

/// Where a default view looks from, towards the bounding-box centre: a side view of a y-up model
/// (the bundled dragon and Spot are y-up). It looks along whichever horizontal axis, x or z, the box
/// is thinner in, so an elongated model shows its long side, from a little above and to one side.
Vec3d default_view_from(const Bounds& box);

struct FiguresSettings {
  int width = 1024, height = 1024;  ///< image size, [1, kMaxImageSide]
  double fov_y_deg = 40;
  double k = 20;                    ///< the window filter's k
  /// Image pixels per visibility pixel, [1, 16]; 0: the median point spacing seen from the camera,
  /// rounded (about one point per visibility pixel, as the paper's rules assume).
  int pixel_scale = 0;
  std::string generator = "pointvis";  ///< named on the page ("pointvis 0.1.0")
};

/// One picture of the sequence.
struct PaperFigure {
  int number = 0;        ///< the paper's figure number: 1, 4, 6, 7, 8
  std::string title;     ///< short, for alt text
  std::string caption;   ///< what it shows
  Stages stages;
  GapMode gaps = GapMode::hide;
  bool depth_test = true;
  std::string file;      ///< PNG in the output folder
  VisibilityStats stats;
};

struct PaperFiguresModel {
  std::string name;   ///< from the input's file name: letters, digits, '-', '_', '.'; unique
  std::string input;
  std::size_t points = 0;
  int pixel_scale = 1, splat_size = 1;
  Camera visibility_camera, image_camera;
  std::vector<PaperFigure> figures;
  std::vector<std::string> warnings;
};

struct PaperFiguresReport {
  FiguresSettings settings;
  std::vector<PaperFiguresModel> models;
  bool complete = true;  ///< false: `error` ended the run after the models listed
  std::string error;
};

/// For each cloud (inputs[i] names clouds[i]): Figures 1, 4, 6, 7 and 8 of the paper (back points
/// only without a depth test; + view-point visibility; window-hidden points marked; removed;
/// filled), each a PNG `NAME_figN.png` in `output_dir`, drawn from default_view_from, with
/// visibility computed at 1/pixel_scale of the image size and each point drawn over its block;
/// then stats.json, then index.html (last, so a page that exists refers to images that exist).
/// When a model fails, stats.json records the models done and the error, no index.html is written,
/// and the error is rethrown. Throws Error(bad_argument) for bad settings or an empty cloud.
PaperFiguresReport write_paper_figures(std::span<const std::string> inputs, std::span<const PointCloud> clouds,
                                       const FiguresSettings& settings, const std::string& output_dir);

/// The shading rule above for one point; `to_eye` and `normal` need not be unit.
Rgb8 shade(Rgb8 base, Vec3d normal, Vec3d to_eye, Vec3d to_light, const Material& material,
           double intensity);

enum class ImageFormat { png, jpeg };
/// The format a file name asks for: .png, or .jpg / .jpeg (any case). Throws Error(bad_argument)
/// naming the path for any other extension, so an image is never written under a wrong name.
ImageFormat image_format_for_path(const std::string& path);

/// PNG through stb_image_write, written atomically. Throws Error(bad_argument) for an image that is
/// not width x height x 3 bytes of a size in [1, kMaxImageSide], Error(write_failed) when the file
/// cannot be written.
void write_png(const std::string& path, const Image& image);
/// The JPEG quality write_jpeg, write_image and encode_image take unless told.
inline constexpr int kDefaultJpegQuality = 95;
/// Baseline JPEG of `quality` in [1, 100] through stb_image_write, written atomically; throws as
/// write_png does, and Error(bad_argument) for a quality out of range.
void write_jpeg(const std::string& path, const Image& image, int quality = kDefaultJpegQuality);
/// write_png or write_jpeg (kDefaultJpegQuality) by image_format_for_path(path).
void write_image(const std::string& path, const Image& image);
/// The bytes write_image writes to `path`, for a writer of its own (FileWriteQueue, files.h);
/// throws as write_image does.
std::string encode_image(const std::string& path, const Image& image);
/// PNG/JPEG/BMP/TGA through stb_image, converted to RGB. Throws Error(bad_input).
Image read_image(const std::string& path);

}  // namespace pointvis
