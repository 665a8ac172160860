// Colouring points from photos (include/pointvis/colorize.h, which states the rules).
//
// Visibility is the paper's pipeline (sections 2.4-2.6) run per view; what this file adds is the
// sampling, the weight and the blend, and the occlusion-edge margin, which reuses the window
// filter's depth-jump rule (section 2.6) on the view's depth buffer.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "colorize_checks.h"
#include "core/projection.h"
#include "pointvis/colorize.h"
#include "pointvis/error.h"

namespace pointvis {
namespace {

using std::size_t;

constexpr int kMaxOcclusionMargin = 64;
// Edge-on views still colour a point nobody else sees, with the least weight.
constexpr double kMinCos = 0.01;

const std::array<double, 256>& linear_table() {
  static const std::array<double, 256> table = [] {
    std::array<double, 256> t{};
    for (int i = 0; i < 256; ++i) {
      const double c = i / 255.0;
      t[static_cast<size_t>(i)] = c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
    }
    return t;
  }();
  return table;
}

}  // namespace

void check_colorize_settings(const ColorizeSettings& s) {
  if (s.occlusion_margin_px < 0 || s.occlusion_margin_px > kMaxOcclusionMargin)
    throw_bad_argument("occlusion_margin_px = " + std::to_string(s.occlusion_margin_px) +
                       " is out of range; expected 0 to " + std::to_string(kMaxOcclusionMargin) + " pixels");
  if (!(std::isfinite(s.border_px) && s.border_px >= 0.5))
    throw_bad_argument("border_px = " + std::to_string(s.border_px) +
                       " is out of range; expected a finite number of pixels >= 0.5 (the bilinear footprint)");
}

namespace {

void check_image(const Image& image, const Camera& camera, size_t view_index) {
  const size_t pixels = static_cast<size_t>(std::max(image.width, 0)) * static_cast<size_t>(std::max(image.height, 0));
  if (image.width != camera.width || image.height != camera.height)
    throw_bad_argument("view " + std::to_string(view_index) + ": the image is " + std::to_string(image.width) + "x" +
                       std::to_string(image.height) + " pixels; expected its camera's " +
                       std::to_string(camera.width) + "x" + std::to_string(camera.height));
  if (image.rgb.size() != 3 * pixels)
    throw_bad_argument("view " + std::to_string(view_index) + ": the image holds " + std::to_string(image.rgb.size()) +
                       " bytes; expected width * height * 3 = " + std::to_string(3 * pixels));
}

/// Smallest depth over the (2r+1) x (2r+1) window around each pixel (clipped at the border):
/// a separable min filter, rows then columns.
std::vector<float> window_min_depth(const DepthBuffer& buffer, int r) {
  const int w = buffer.width, h = buffer.height;
  auto at = [w](int x, int y) { return static_cast<size_t>(y) * static_cast<size_t>(w) + static_cast<size_t>(x); };
  std::vector<float> rows(buffer.depth.size()), out(buffer.depth.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float m = std::numeric_limits<float>::infinity();
      for (int xx = std::max(0, x - r); xx <= std::min(w - 1, x + r); ++xx) m = std::min(m, buffer.depth[at(xx, y)]);
      rows[at(x, y)] = m;
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float m = std::numeric_limits<float>::infinity();
      for (int yy = std::max(0, y - r); yy <= std::min(h - 1, y + r); ++yy) m = std::min(m, rows[at(x, yy)]);
      out[at(x, y)] = m;
    }
  return out;
}

/// Bilinear sample in linear light at image coordinates (u, v); pixel centres at i + 0.5.
std::array<double, 3> sample_linear(const Image& image, double u, double v) {
  const auto& lin = linear_table();
  const double x = u - 0.5, y = v - 0.5;
  const int last_x = image.width - 1, last_y = image.height - 1;
  const int x0 = std::clamp(static_cast<int>(std::floor(x)), 0, std::max(last_x - 1, 0));
  const int y0 = std::clamp(static_cast<int>(std::floor(y)), 0, std::max(last_y - 1, 0));
  const int x1 = std::min(x0 + 1, last_x), y1 = std::min(y0 + 1, last_y);
  const double tx = std::clamp(x - x0, 0.0, 1.0), ty = std::clamp(y - y0, 0.0, 1.0);
  const int xs[2] = {x0, x1}, ys[2] = {y0, y1};
  const double wx[2] = {1 - tx, tx}, wy[2] = {1 - ty, ty};
  std::array<double, 3> c{0, 0, 0};
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      const double wt = wx[i] * wy[j];
      const size_t p = (static_cast<size_t>(ys[j]) * static_cast<size_t>(image.width) + static_cast<size_t>(xs[i])) * 3;
      for (size_t ch = 0; ch < 3; ++ch) c[ch] += wt * lin[image.rgb[p + ch]];
    }
  return c;
}

}  // namespace

double srgb_to_linear(std::uint8_t value) { return linear_table()[value]; }

std::uint8_t linear_to_srgb(double linear) {
  if (!(linear > 0)) return 0;  // also NaN
  if (linear >= 1) return 255;
  const double c = linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1 / 2.4) - 0.055;
  return static_cast<std::uint8_t>(std::clamp(std::lround(c * 255.0), 0L, 255L));
}

ColorAccumulator make_color_accumulator(size_t point_count) {
  ColorAccumulator a;
  a.weight.assign(point_count, 0.0);
  a.linear_rgb.assign(3 * point_count, 0.0);
  a.views.assign(point_count, 0);
  return a;
}

namespace {

// Stage 2's depth buffer over the points in view that are not back points: what
// compute_visibility builds, and what the occlusion-edge test reads.
DepthBuffer candidate_depth_buffer(const Camera& camera, const PointsView& cloud, const VisibilitySettings& s) {
  std::vector<std::uint8_t> candidates(cloud.size(), 1);
  if (s.stages.back_points && cloud.has_normals()) remove_back_points(camera, cloud.positions, cloud.normals, candidates);
  return build_depth_buffer(camera, cloud.positions, candidates);
}

}  // namespace

ColorizeViewStats add_visible_view_colors(ColorAccumulator& acc, const PointsView& world_cloud, const Camera& world_camera,
                                          const Image& image, std::span<const std::uint8_t> visible,
                                          const ColorizeSettings& settings, size_t view_index) {
  // A camera in world coordinates meets positions relative to the cloud's origin here, once.
  const LocalFrame local = in_local_frame(world_camera, world_cloud);
  const Camera& camera = local.camera;
  const PointsView& cloud = local.points;
  const auto t0 = std::chrono::steady_clock::now();
  check_colorize_settings(settings);
  validate_camera(camera);
  check_image(image, camera, view_index);
  const size_t n = cloud.size();
  if (acc.weight.size() != n || acc.linear_rgb.size() != 3 * n || acc.views.size() != n)
    throw_bad_argument("colour accumulator holds " + std::to_string(acc.weight.size()) + " points; expected the cloud's " +
                       std::to_string(n) + " (use make_color_accumulator)");
  if (visible.size() != n)
    throw_bad_argument("view " + std::to_string(view_index) + ": a visible mask of " + std::to_string(visible.size()) +
                       " entries for " + std::to_string(n) + " points");
  validate_point_cloud(cloud, "cloud");

  const bool edge_test = settings.occlusion_margin_px > 0 && settings.visibility.stages.depth;
  const std::vector<float> nearest_around =
      edge_test ? window_min_depth(candidate_depth_buffer(camera, cloud, settings.visibility), settings.occlusion_margin_px)
                : std::vector<float>{};
  const double inv_k = 1.0 / settings.visibility.window.k;

  const detail::ProjectionMatrix P = detail::projection_matrix(camera);
  const bool orthographic = camera.projection == Projection::orthographic;
  const Vec3d eye = eye_position(camera);
  const double pixels_per_area = camera.fx * camera.fy;  // (pixels per world unit at distance 1)^2
  const double b = settings.border_px;
  const double w_max = camera.width - b, h_max = camera.height - b;

  ColorizeViewStats stats;
  for (size_t i = 0; i < n; ++i) {
    if (!visible[i]) continue;
    ++stats.visible;
    const Vec3f p = cloud.positions[i];
    float u = 0, v = 0, z = 0;
    std::uint32_t pixel = 0;
    float pixel_depth = 0;
    if (!detail::project_image(P, p, u, v, z) || !detail::project_to_pixel(P, camera.width, camera.height, p, pixel, pixel_depth))
      continue;  // visible implies in view; kept for safety
    if (!(u >= b && v >= b && u <= w_max && v <= h_max)) {
      ++stats.near_border;
      continue;
    }
    if (edge_test && static_cast<double>(z) - nearest_around[pixel] > static_cast<double>(z) * inv_k) {
      ++stats.occlusion_edge;
      continue;
    }
    const Vec3d pd = to_double(p);
    double cos_theta = 1;
    if (cloud.has_normals())
      cos_theta = std::abs(dot(normalize(to_double(cloud.normals[i])), direction_to_camera(camera, pd)));
    double w = std::max(cos_theta, kMinCos) * pixels_per_area;
    if (!orthographic) {
      const Vec3d d = eye - pd;
      const double d2 = dot(d, d);
      if (!(d2 > 0)) continue;
      w /= d2;
    }
    const auto c = sample_linear(image, u, v);
    acc.weight[i] += w;
    for (size_t ch = 0; ch < 3; ++ch) acc.linear_rgb[3 * i + ch] += w * c[ch];
    if (acc.views[i] < std::numeric_limits<std::uint16_t>::max()) ++acc.views[i];
    ++stats.coloured;
  }
  stats.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return stats;
}

ColorizeViewStats add_view_colors(ColorAccumulator& acc, const PointsView& cloud, const Camera& camera,
                                  const Image& image, const ColorizeSettings& settings, size_t view_index) {
  const auto t0 = std::chrono::steady_clock::now();
  check_colorize_settings(settings);
  check_image(image, camera, view_index);
  const VisibilityResult vis = compute_visibility(camera, cloud, settings.visibility);
  for (const auto& w : vis.warnings)
    if (std::find(acc.warnings.begin(), acc.warnings.end(), w) == acc.warnings.end()) acc.warnings.push_back(w);
  ColorizeViewStats stats = add_visible_view_colors(acc, cloud, camera, image, vis.visible, settings, view_index);
  stats.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return stats;
}

ColorizeResult finish_colors(const ColorAccumulator& acc, const PointsView& cloud, const ColorizeSettings& settings) {
  const size_t n = cloud.size();
  if (acc.weight.size() != n || acc.linear_rgb.size() != 3 * n || acc.views.size() != n)
    throw_bad_argument("colour accumulator holds " + std::to_string(acc.weight.size()) + " points; expected the cloud's " +
                       std::to_string(n) + " (use make_color_accumulator)");
  if (cloud.has_colors() && cloud.colors.size() != n)
    throw_bad_input(ErrorLocation{}, std::to_string(cloud.colors.size()) + " colors for " + std::to_string(n) +
                                         " points; expected one per point or none");
  ColorizeResult r;
  r.colors.resize(n);
  r.views = acc.views;
  r.coloured.assign(n, 0);
  r.warnings = acc.warnings;
  const bool keep_own = cloud.has_colors() && !settings.flag_unseen;
  for (size_t i = 0; i < n; ++i) {
    const double w = acc.weight[i];
    if (acc.views[i] > 0 && w > 0) {
      r.colors[i] = {linear_to_srgb(acc.linear_rgb[3 * i] / w), linear_to_srgb(acc.linear_rgb[3 * i + 1] / w),
                     linear_to_srgb(acc.linear_rgb[3 * i + 2] / w)};
      r.coloured[i] = 1;
      ++r.coloured_count;
    } else {
      r.colors[i] = keep_own ? cloud.colors[i] : settings.unseen_color;
    }
  }
  return r;
}

ColorizeResult colorize(const PointsView& cloud, std::span<const Camera> cameras, std::span<const Image> images,
                        const ColorizeSettings& settings, const ColorizeProgress& progress) {
  if (cameras.size() != images.size())
    throw_bad_argument(std::to_string(cameras.size()) + " cameras and " + std::to_string(images.size()) +
                       " images; expected one image per camera");
  for (size_t v = 0; v < cameras.size(); ++v) check_image(images[v], cameras[v], v);
  return colorize_views(
      cloud, cameras, [&](std::size_t view, Image&, std::string&) { return &images[view]; }, settings, progress);
}

}  // namespace pointvis
