// The splat size and visibility resolution that make a sampled surface look closed on screen
// (color_map.h, screen_scale_for), and the coarser camera the visibility then runs on.
#include <algorithm>
#include <cmath>
#include <vector>

#include "pointvis/color_map.h"
#include "pointvis/error.h"
#include "pointvis/visibility.h"

namespace pointvis {
namespace {

constexpr int kMaxPixelScale = 16;
constexpr int kMaxSplat = 64;
constexpr std::size_t kDepthSamples = 4096;
// Splat pixels per nearest-neighbour spacing on screen. A jittered grid of cell c (how scanners and
// mesh vertices spread: one point per cell) has gaps up to 2c between neighbours and a median
// nearest-neighbour distance of about 0.63c, so a square splat of 2c = 3.2 x that distance covers
// every pixel; screen_scale_test checks it on such planes, dense, sparse and receding.
constexpr double kSplatPerSpacing = 3.2;

}  // namespace

ScreenScale screen_scale_for(const Camera& camera, std::span<const Vec3f> positions, double world_spacing) {
  validate_camera(camera);
  ScreenScale scale;
  if (positions.empty()) return scale;
  // Depths of an even stride of the points in front of the camera: the spacing on screen is the
  // world spacing over the depth, and the near quarter is what shows holes first.
  std::vector<double> depths;
  const std::size_t stride = std::max<std::size_t>(1, positions.size() / kDepthSamples);
  for (std::size_t i = 0; i < positions.size(); i += stride) {
    if (!is_usable_position(positions[i])) continue;
    const double z = to_camera(camera, to_double(positions[i])).z;
    if (z > 0) depths.push_back(z);
  }
  if (depths.empty()) return scale;
  if (!(world_spacing > 0)) world_spacing = estimate_point_spacing(positions);
  if (!(world_spacing > 0)) return scale;
  double pixels_per_unit = camera.fy;
  if (camera.projection == Projection::perspective) {
    auto quarter = depths.begin() + static_cast<std::ptrdiff_t>(depths.size() / 4);
    std::nth_element(depths.begin(), quarter, depths.end());
    pixels_per_unit = camera.fy / *quarter;
  }
  scale.spacing_px = world_spacing * pixels_per_unit;
  if (!std::isfinite(scale.spacing_px)) return {0, 1, 1};
  scale.pixel_scale = static_cast<int>(std::clamp(std::round(scale.spacing_px), 1.0, double(kMaxPixelScale)));
  int splat = static_cast<int>(std::clamp(std::ceil(kSplatPerSpacing * scale.spacing_px), 1.0, double(kMaxSplat)));
  if (scale.pixel_scale > 1) splat = std::max(splat, scale.pixel_scale + 2);
  scale.splat_size = std::min(splat, kMaxSplat);
  return scale;
}

Camera scaled_down_camera(const Camera& camera, int scale) {
  validate_camera(camera);
  if (scale < 1) throw_bad_argument("scaled_down_camera: scale " + std::to_string(scale) + "; expected at least 1");
  if (scale == 1) return camera;
  Camera c = camera;
  c.width = std::max(1, static_cast<int>(std::lround(static_cast<double>(camera.width) / scale)));
  c.height = std::max(1, static_cast<int>(std::lround(static_cast<double>(camera.height) / scale)));
  const double sx = static_cast<double>(c.width) / camera.width, sy = static_cast<double>(c.height) / camera.height;
  c.fx *= sx, c.cx *= sx, c.fy *= sy, c.cy *= sy;
  validate_camera(c);
  return c;
}

int hole_radius_for_splat(int splat_size) { return std::clamp(splat_size + 1, 2, kMaxHoleRadius); }

}  // namespace pointvis
