// Colouring a point cloud from photos taken by known cameras (a COLMAP reconstruction, colmap.h):
// each point takes the colours of the photos whose camera sees it, and only of those, so the
// wall behind a chair is not painted with the chair.
//
// Per view:
// 1. Which points the camera sees: the visible mask of compute_visibility (visibility.h; computed
//    by the fast path, compute_visible_mask, which gives the same mask) with the settings'
//    VisibilitySettings (by default the library's, VisibilityMode::surface, so every point of the
//    seen surface counts, not one per pixel).
// 2. Occlusion edges: a visible point whose pixel has, within `occlusion_margin_px` pixels, a
//    point of the depth buffer (stage 2's, over the points in view and not back points) nearer by more than 1/k of its depth (the window filter's jump
//    rule, WindowFilterSettings::k) is not coloured from this view. Real photos and their
//    reconstructed poses disagree by a pixel or two at silhouettes, and the bilinear sample
//    reaches one pixel, so without this margin the occluder's colour bleeds onto the surface
//    just beside it.
// 3. Points whose projection is within `border_px` of the image border are skipped.
// 4. The sample: bilinear interpolation of the image at the point's image coordinates (u, v)
//    (camera.h: pixel centres at i + 0.5, lens distortion applied), between the four pixels
//    whose centres surround (u, v).
// 5. The weight, the image's resolution on the surface: pixels per unit of surface area,
//      w = |cos theta| * fx * fy / d^2   (perspective),   w = |cos theta| * fx * fy   (orthographic),
//    theta the angle between the point's normal and the direction to the camera (cos = 1 when
//    the cloud has no normals), d the distance from the point to the eye. So near, frontal
//    views dominate grazing and distant ones, and views with a longer lens or more pixels
//    count more. |cos| is clamped to at least 0.01 so a point seen only edge-on still gets a
//    colour. The absolute value keeps the weight right for unoriented normals (which also need
//    `visibility.stages.back_points = false`, or stage 1 drops the points whose normal points
//    away); with oriented normals stage 1 has already removed the back points.
//
// Blend: the weighted mean in linear RGB (each 8-bit sRGB value decoded with the sRGB transfer
// curve, the bilinear sample and the mean taken in linear light, the result encoded back to
// 8-bit sRGB with rounding). A uniform region therefore keeps its colour exactly.
//
// Points coloured by no view keep their own colour when the cloud has colours (unless
// `flag_unseen`), and otherwise get `unseen_color`.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "pointvis/camera.h"
#include "pointvis/colmap.h"
#include "pointvis/point_cloud.h"
#include "pointvis/render.h"
#include "pointvis/visibility.h"

namespace pointvis {

struct ColorizeSettings {
  /// Visibility per view; surface mode by default (see the top of this file).
  VisibilitySettings visibility;
  /// Step 2: pixels around a point's pixel searched for a nearer surface. 0 turns the test off.
  /// Must be in [0, 64].
  int occlusion_margin_px = 2;
  /// Step 3: projections with u < border_px, u > width - border_px (same for v) are skipped.
  /// Must be finite and at least 0.5 (the bilinear footprint). Default 1 pixel.
  double border_px = 1;
  /// Colour of points no view coloured, when the cloud has no colours or `flag_unseen` is set.
  Rgb8 unseen_color{255, 0, 255};
  /// true: unseen points get `unseen_color` even when the cloud has colours of its own.
  bool flag_unseen = false;
  /// colorize_views, colorize and colorize_colmap, for a cloud without normals: estimate them once
  /// (normals_for_visibility, pipeline.h: turned to face what the photos' cameras see) and use them
  /// for the visibility and the weight, so back-point removal keeps the far side of an object from
  /// taking its near side's colours. false: no normals (stage 1 skipped, cos theta = 1).
  /// add_view_colors uses the cloud as given.
  bool estimate_missing_normals = true;
};

/// What one view contributed.
struct ColorizeViewStats {
  std::size_t visible = 0;        ///< points compute_visibility found visible
  std::size_t coloured = 0;       ///< of those, points that took a sample from this view
  std::size_t near_border = 0;    ///< skipped by step 3
  std::size_t occlusion_edge = 0; ///< skipped by step 2
  double ms = 0;                  ///< visibility + sampling
  bool skipped = false;           ///< colorize_views: the photo source had no photo for the view
  std::string photo;              ///< colorize_colmap: the file the photo was read from
};

/// Running weighted sums over views, one entry per point. Built by make_color_accumulator, fed
/// one view at a time by add_view_colors (so a caller can load one photo at a time), turned into
/// colours by finish_colors.
struct ColorAccumulator {
  std::vector<double> weight;         ///< sum of w per point
  std::vector<double> linear_rgb;     ///< sum of w * linear colour, 3 per point
  std::vector<std::uint16_t> views;   ///< views that coloured the point (saturates at 65535)
  std::vector<std::string> warnings;  ///< distinct warnings of compute_visibility
};

ColorAccumulator make_color_accumulator(std::size_t point_count);

/// Steps 1-5 for one view, adding to `accumulator`. `view_index` only names the view in errors.
/// Throws Error(bad_argument) for an image whose size differs from the camera's (or whose pixel
/// array is not width * height * 3 bytes), an accumulator of another size, bad settings or a bad
/// camera; Error(bad_input) for attribute arrays of the wrong length or NaN coordinates.
ColorizeViewStats add_view_colors(ColorAccumulator& accumulator, const PointsView& cloud, const Camera& camera,
                                  const Image& image, const ColorizeSettings& settings = {},
                                  std::size_t view_index = 0);

/// Steps 2-5 for one view whose visible mask (one entry per point, nonzero = visible) is already
/// known, as compute_visible_masks hands it over; add_view_colors is this after the mask. Throws as
/// add_view_colors does, and Error(bad_argument) for a mask of another length.
ColorizeViewStats add_visible_view_colors(ColorAccumulator& accumulator, const PointsView& cloud, const Camera& camera,
                                          const Image& image, std::span<const std::uint8_t> visible,
                                          const ColorizeSettings& settings = {}, std::size_t view_index = 0);

struct ColorizeResult {
  std::vector<Rgb8> colors;               ///< per point: the blend, or the unseen rule
  std::vector<std::uint16_t> views;       ///< per point: views that coloured it
  std::vector<std::uint8_t> coloured;     ///< per point: 1 when at least one view coloured it
  std::size_t coloured_count = 0;
  std::vector<ColorizeViewStats> per_view;  ///< filled by colorize(), empty from finish_colors
  std::vector<std::string> warnings;
};

/// The blend of the accumulated views (see the top of this file).
ColorizeResult finish_colors(const ColorAccumulator& accumulator, const PointsView& cloud,
                             const ColorizeSettings& settings = {});

/// Called after each view of colorize() with its index (0-based), the view count and its stats.
using ColorizeProgress = std::function<void(std::size_t view, std::size_t views, const ColorizeViewStats&)>;

/// Where colorize_views takes the photo of view `view` from: a pointer to it, valid until the next
/// call (`storage` may hold it), or null to skip the view, with `skip_note` saying why (it becomes
/// a warning). Called once per view, in view order; it may throw (the error ends colorize_views).
using PhotoSource = std::function<const Image*(std::size_t view, Image& storage, std::string& skip_note)>;

/// Every view of `cameras`, one photo at a time: the visible masks of all views through one
/// compute_visible_masks call (normals as `settings.estimate_missing_normals` says, the point
/// spacing once, the views in order), then for each view its photo from `photos` and
/// add_visible_view_colors; then finish_colors. `progress` after each view. per_view holds every
/// view (skipped ones marked). Throws as add_view_colors and compute_visible_masks do, and what
/// `photos` throws.
ColorizeResult colorize_views(const PointsView& cloud, std::span<const Camera> cameras, const PhotoSource& photos,
                              const ColorizeSettings& settings = {}, const ColorizeProgress& progress = {});

/// All views: cameras[i] took images[i] (colorize_views over them). Throws Error(bad_argument) when
/// the two spans differ in length, and as colorize_views. No views: every point is unseen.
ColorizeResult colorize(const PointsView& cloud, std::span<const Camera> cameras, std::span<const Image> images,
                        const ColorizeSettings& settings = {}, const ColorizeProgress& progress = {});

/// How colorize_colmap finds the photos.
struct ColmapPhotoSettings {
  /// Skip the images of the model whose photo does not exist (with a warning) instead of failing.
  bool skip_missing = false;
  /// Image names are paths relative to the photo folder; one that leads outside it (an absolute
  /// path, or "../" climbing above it, as a model from elsewhere may hold) is refused unless this
  /// is set. Symbolic links inside the folder are followed either way.
  bool allow_outside_folder = false;
};

struct ColmapColorizeResult {
  ColorizeResult colors;            ///< per_view[i] is images[i]
  std::vector<ColmapImage> images;  ///< the model's registered images, in images.txt order
  std::size_t photos_used = 0;      ///< views not skipped
};

/// Colours `cloud` from a COLMAP reconstruction: read_colmap_text(colmap_dir) for the cameras, the
/// photos `images_dir / NAME` read one at a time (so memory holds the cloud and one photo), then
/// colorize_views. Throws Error(bad_input) before any work for an `images_dir` that is not a folder,
/// a model without images, or an image name that leaves the folder (unless allowed), naming it;
/// during the work for a missing photo (unless skip_missing) or one whose size is not its camera's
/// (naming the file); and as read_colmap_text and colorize_views do.
ColmapColorizeResult colorize_colmap(const PointsView& cloud, const std::string& colmap_dir, const std::string& images_dir,
                                     const ColorizeSettings& settings = {}, const ColmapPhotoSettings& photos = {},
                                     const ColorizeProgress& progress = {});

/// The sRGB transfer curve: 8-bit value -> linear light in [0, 1], and back with rounding.
double srgb_to_linear(std::uint8_t value);
std::uint8_t linear_to_srgb(double linear);

}  // namespace pointvis
