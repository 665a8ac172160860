// Looking at a per-point value: a perceptual colour map, per-point colours from values or a mask,
// a legend strip drawn into an image, a visibility preview, and the splat size that makes a
// surface look closed on screen. What `render --color-by`, `visible --preview` and the Python
// module's `render(..., color_by=...)` draw.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "pointvis/camera.h"
#include "pointvis/pipeline.h"
#include "pointvis/point_cloud.h"
#include "pointvis/render.h"

namespace pointvis {

// ---- Colour map (color_map.cpp) -----------------------------------------------------------------

/// Viridis (van der Walt and Smith's perceptually uniform map, matplotlib's default): dark purple
/// at t = 0 through blue and green to yellow at t = 1, lightness rising steadily, readable in grey
/// and by the colour-blind. Piecewise linear between its colours at t = 0, 1/9, ..., 1
/// (#440154 #482878 #3e4989 #31688e #26828e #1f9e89 #35b779 #6ece58 #b5de2b #fde725), within a few
/// levels of the 256-entry table. t is clamped to [0, 1]; NaN gives the t = 0 colour.
Rgb8 viridis(double t);

/// The finite values' smallest and largest; `finite` counts them (0: lo = hi = 0).
struct ValueRange {
  double lo = 0, hi = 0;
  std::size_t finite = 0;
};
ValueRange finite_range(std::span<const double> values);

/// Colour of a value without one (NaN or infinite): mid grey, outside viridis.
inline constexpr Rgb8 kNoValueColor{128, 128, 128};

/// One colour per value: viridis((v - lo) / (hi - lo)), the middle colour when lo == hi, and
/// kNoValueColor for non-finite values. Throws Error(bad_argument) for a non-finite range or
/// hi < lo.
std::vector<Rgb8> colors_for_values(std::span<const double> values, ValueRange range);

/// Colours of a visibility picture: points a mask sets, and the others.
inline constexpr Rgb8 kVisibleColor{240, 130, 30};
inline constexpr Rgb8 kHiddenColor{150, 150, 150};

/// `set` where mask[i] is nonzero, else `unset`.
std::vector<Rgb8> colors_for_mask(std::span<const std::uint8_t> mask, Rgb8 set = kVisibleColor,
                                  Rgb8 unset = kHiddenColor);

// ---- Legend (legend.cpp, bitmap_font.cpp) -------------------------------------------------------

/// What a legend strip says: `title` above either a viridis bar from range.lo (left) to range.hi
/// (right), labelled with both numbers (integers when `integers`), or, when `swatches` is not
/// empty, one coloured square per entry with its label.
struct ColorLegend {
  std::string title;
  ValueRange range;
  bool integers = false;
  std::vector<std::pair<Rgb8, std::string>> swatches;
};

/// Height in pixels of the strip draw_legend draws on an image `image_height` tall.
int legend_height(int image_height);

/// Draws `legend` over the bottom legend_height(image.height) rows of `image`, on a white panel
/// with a grey rule above it. Text is a 5 x 7 pixel font scaled with the image (digits, letters in
/// upper case, ". - + _ : ( ) / %", others as '?'); what does not fit is cut off at the image's
/// edge, never drawn outside it. Throws Error(bad_argument) for an image whose pixels are not
/// width x height x 3 bytes.
void draw_legend(Image& image, const ColorLegend& legend);

/// Draws `text` with its top-left corner at (x, y), each font pixel a `scale` x `scale` block,
/// clipped to the image. Returns the x just past the last character.
int draw_text(Image& image, int x, int y, std::string_view text, int scale, Rgb8 color);

/// "%.4g" of a value, or the integer it rounds to when `integer`.
std::string legend_number(double value, bool integer);

// ---- Splat size from the point spacing (screen_scale.cpp) ---------------------------------------

/// How a view of a cloud is drawn so that a sampled surface looks closed.
struct ScreenScale {
  double spacing_px = 0;  ///< point spacing on screen, in image pixels
  int pixel_scale = 1;    ///< visibility computed at 1/pixel_scale of the image size, [1, 16]
  int splat_size = 1;     ///< pixels across each drawn point, [1, 64]
};

/// The point spacing seen from `camera`: `world_spacing` (0: estimate_point_spacing, the median
/// nearest-neighbour distance) times fy over the depth of the nearer quarter of the points in front
/// of the camera (the 25th percentile of camera z over up to 4096 evenly strided points), so that
/// the near half of a receding surface closes as well as the middle; for an orthographic camera,
/// times fy alone. Then pixel_scale = that spacing rounded, in [1, 16] (the paper's per-pixel
/// rules assume about one point per pixel, section 2.5); splat_size = 3.2 x the spacing rounded up
/// (a jittered grid's gaps reach two cells, about 3.2 nearest-neighbour distances), at least
/// pixel_scale + 2 when pixel_scale > 1 (a splat is centred anywhere in its block), in [1, 64].
/// A cloud with no point in front of the camera gets {0, 1, 1}.
ScreenScale screen_scale_for(const Camera& camera, std::span<const Vec3f> positions, double world_spacing = 0);

/// The close_holes radius (render.h) that goes with splats of `splat_size`: a splat and one pixel,
/// so that a gap up to about two splats wide inside a surface closes (the gaps a random sample
/// leaves between splats of 3 spacings: a pixel is uncovered with probability exp(-density x
/// splat area), and such pixels cluster).
int hole_radius_for_splat(int splat_size);

/// The same view at 1/scale the resolution: width and height divided by `scale` and rounded (at
/// least 1), fx, cx scaled by the new width over the old, fy, cy by the heights, pose and
/// distortion unchanged, so each of its pixels covers about a scale x scale block of `camera`'s.
/// Throws Error(bad_argument) for scale < 1 or a bad camera.
Camera scaled_down_camera(const Camera& camera, int scale);

// ---- Visibility preview (mask_preview.cpp) ------------------------------------------------------

/// The view with every point drawn through a depth test, those `visible` sets in their own colour
/// (kVisibleColor when the cloud has none) and the others kHiddenColor, shaded when the points have
/// normals and settings.shading; settings.splat_size 0 takes screen_scale_for's. Grey pixels are
/// hidden points that a plain depth buffer would show: the front surface the visibility removed,
/// or back surfaces through gaps. A legend names the two colours and their counts. Throws
/// Error(bad_argument) for a mask of another length than `points`, and as draw_points does.
Image render_mask_preview(const Camera& camera, const PointsView& points, std::span<const std::uint8_t> visible,
                          const RenderSettings& settings = {});

}  // namespace pointvis

namespace pointvis {

// ---- Colouring a cloud by a value (color_by.cpp) ------------------------------------------------

/// What a picture coloured by a value paints: one colour per point, and the legend that explains
/// them.
struct PointColoring {
  std::vector<Rgb8> colors;
  ColorLegend legend;
};

/// kVisibleColor where the mask is set, kHiddenColor elsewhere; legend swatches
/// "visible N" and "hidden M" (the counts), titled `title`.
PointColoring color_by_mask(std::span<const std::uint8_t> mask, const std::string& title);

/// Whole-number values spanning fewer than this many integers get a swatch per value present.
inline constexpr std::size_t kMaxValueSwatches = 12;

/// viridis over the values' finite range (colors_for_values), titled `title`. The legend is the
/// bar, its ends labelled as integers when every finite value is one; when every finite value is
/// a whole number and they span fewer than kMaxValueSwatches integers (view counts of a small
/// batch), one swatch per value present instead, labelled with it. Values are not required to be
/// finite (non-finite ones get kNoValueColor).
PointColoring color_by_values(std::span<const double> values, const std::string& title);

/// The values of one numeric vertex property: "x", "y", "z" (world coordinates, origin added), or
/// the name of one of `cloud.extra` (as read: intensity, view_count, scalar_*, ...), or "red",
/// "green", "blue" of the colours. Throws Error(bad_argument) naming the properties the cloud has
/// when it has none of that name.
std::vector<double> point_property(const PointCloud& cloud, const std::string& name);

/// A mask file for `points` points: packed bits (a .bits file, unpack_mask_bits) or text lines of 0
/// and 1 (read_mask_file). Throws Error(bad_input) naming the file when it is unreadable or holds
/// another number of points.
std::vector<std::uint8_t> read_point_mask(const std::string& path, std::size_t points);

/// Per-point view counts as `pointvis visible --view-count` writes them: a PLY with a `view_count`
/// vertex property, or text with one non-negative integer per line. Throws Error(bad_input) naming
/// the file (and line) for anything else or another number of points.
std::vector<double> read_view_counts(const std::string& path, std::size_t points);

// ---- Pictures that look closed (render_closed_views.cpp, frame_view.cpp) ---------------------------

/// render_views (pipeline.h), except that render.splat_size 0 chooses, per view,
/// screen_scale_for(camera, points): the visibility then runs on scaled_down_camera(camera,
/// pixel_scale), so that a sparse cloud still has about one point per visibility pixel, and each
/// visible point is drawn on the full image as a splat_size splat, so that the surface looks
/// closed; the stats are of the scaled-down view. A fixed splat_size draws as render_views does.
/// `scales`, when given, receives what each view used ({0, 1, splat_size} for a fixed size).
/// Throws and records failures as render_views does.
VisibleMasksResult render_closed_views(const PointsView& points, std::span<const Camera> cameras,
                                       const VisibleMasksSettings& settings, const RenderSettings& render,
                                       const RenderedViewCallback& on_image, std::vector<ScreenScale>* scales = nullptr);

/// A look-at camera that shows the whole box (its bounding sphere fits the vertical and horizontal
/// field of view), aimed at the box centre. With `eye`: from there when the sphere fits from there,
/// else from the point on the line from the centre through `eye` where it just fits (never nearer
/// than `eye`, never on the other side). Without: frame_bounds from default_view_from(box). Throws
/// Error(bad_argument) for an empty box, an eye at the centre, or a bad size, fov or up.
Camera frame_view(const Bounds& box, const Vec3d* eye, int width = 1024, int height = 1024, double fov_y_deg = 40,
                  Vec3d up = {0, 1, 0});

}  // namespace pointvis
