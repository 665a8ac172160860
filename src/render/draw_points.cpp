// Drawing points as pixels or splats with a depth buffer (paper Figure 8: pure point-based
// rendering, "no need to define area for each point"; splats are offered for the comparison the
// paper's section 4 draws with splat renderers).
//
// Splat footprint, size N (pixels across):
// - square: the N x N pixels whose centres are nearest to the projected point (u, v). Along u that
//   is the pixels whose centre c satisfies -N/2 < c - u <= N/2, i.e. the first one is
//   floor(u) - (N-1)/2 for odd N (the point's own pixel in the middle) and floor(u + 1/2) - N/2
//   for even N. Same along v.
// - disk: the pixels of that square whose centre lies within N/2 of (u, v). For N = 1 the disk is
//   the point's own pixel, like the square (a radius of 1/2 could otherwise miss every centre).
// Every pixel of a splat gets the point's depth and colour.
//
// Which pixel a point lands in is detail::project_to_pixel() (core/projection.h), the one
// definition that pixel_of() and the visibility pass use too, so a 1-pixel rendering of the visible points shows
// exactly the pixels of the visibility depth buffer.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/render.h"
#include "core/projection.h"

namespace pointvis {
namespace {

constexpr int kMaxSplatSize = 64;
constexpr std::uint32_t kNoWinner = std::numeric_limits<std::uint32_t>::max();

struct ProjectedPoint {
  float u = 0, v = 0;  ///< image coordinates
  float depth = 0;     ///< camera z, > 0
  int px = 0, py = 0;  ///< the point's own pixel, floor(u) and floor(v)
};

// Projects `p`. Returns false when it is behind the camera, or outside the image and, when
// `reach` > 0, too far outside for a splat reaching `reach` pixels from it to touch the image.
bool project_point(const detail::ProjectionMatrix& proj, int width, int height, Vec3f p, float reach,
                   ProjectedPoint& out) {
  std::uint32_t pixel = 0;
  float depth = 0;
  // u and v (the same computation, which the compiler shares) are needed for the splat
  // footprint and for splat centres just outside the image.
  float u = 0, v = 0;
  if (!detail::project_image(proj, p, u, v, depth)) return false;
  if (detail::project_to_pixel(proj, width, height, p, pixel, depth)) {
    const auto w = static_cast<std::uint32_t>(width);
    out = {u, v, depth, static_cast<int>(pixel % w), static_cast<int>(pixel / w)};
    return true;
  }
  if (!(reach > 0)) return false;
  if (!(u > -reach && u < static_cast<float>(width) + reach && v > -reach &&
        v < static_cast<float>(height) + reach))
    return false;
  out = {u, v, depth, static_cast<int>(std::floor(u)), static_cast<int>(std::floor(v))};
  return true;
}

void check_framebuffer(const Framebuffer& target, const Camera& camera) {
  const std::size_t pixels = static_cast<std::size_t>(camera.width) * static_cast<std::size_t>(camera.height);
  if (target.color.width != camera.width || target.color.height != camera.height ||
      target.color.rgb.size() != 3 * pixels || target.depth.size() != pixels)
    throw_bad_argument("framebuffer is " + std::to_string(target.color.width) + "x" +
                       std::to_string(target.color.height) + " with " + std::to_string(target.color.rgb.size()) +
                       " colour bytes and " + std::to_string(target.depth.size()) +
                       " depths; expected the camera's " + std::to_string(camera.width) + "x" +
                       std::to_string(camera.height) + " (use make_framebuffer)");
}

void check_per_point(std::size_t got, std::size_t points, const char* what) {
  if (got != 0 && got != points)
    throw_bad_argument(std::string("draw_points: ") + what + " has " + std::to_string(got) + " entries for " +
                       std::to_string(points) + " points; expected one per point or none");
}

// First pixel of the splat along one axis (see the footprint rule at the top of the file).
int splat_start(float coordinate, int floor_coordinate, int size) {
  if (size % 2 == 1) return floor_coordinate - size / 2;
  return static_cast<int>(std::floor(coordinate + 0.5f)) - size / 2;
}

}  // namespace

Framebuffer make_framebuffer(const Camera& camera, Rgb8 background) {
  validate_camera(camera);
  const std::size_t pixels = static_cast<std::size_t>(camera.width) * static_cast<std::size_t>(camera.height);
  Framebuffer fb;
  fb.color.width = camera.width;
  fb.color.height = camera.height;
  fb.color.rgb.resize(3 * pixels);
  for (std::size_t i = 0; i < pixels; ++i) {
    fb.color.rgb[3 * i] = background.r;
    fb.color.rgb[3 * i + 1] = background.g;
    fb.color.rgb[3 * i + 2] = background.b;
  }
  fb.depth.assign(pixels, std::numeric_limits<float>::infinity());
  return fb;
}

void draw_points(Framebuffer& target, const Camera& camera, const PointsView& points,
                 std::span<const std::uint8_t> mask, const RenderSettings& settings,
                 std::span<const std::uint8_t> marked) {
  validate_camera(camera);
  check_framebuffer(target, camera);
  const int size = settings.splat_size;
  if (size < 1 || size > kMaxSplatSize)
    throw_bad_argument("splat_size = " + std::to_string(size) + " is out of range; expected 1 to " +
                       std::to_string(kMaxSplatSize) + " pixels");
  const std::size_t n = points.size();
  check_per_point(mask.size(), n, "mask");
  check_per_point(marked.size(), n, "marked");
  check_per_point(points.normals.size(), n, "normals");
  check_per_point(points.colors.size(), n, "colors");
  if (n >= kNoWinner)
    throw_bad_argument("draw_points: " + std::to_string(n) + " points; expected fewer than 2^32 - 1 per call");

  const detail::ProjectionMatrix proj = detail::projection_matrix(camera);
  const bool lit = settings.shading && points.has_normals();
  const bool disk = settings.splat_shape == SplatShape::disk && size > 1;
  const float half = 0.5f * static_cast<float>(size);
  const float radius_squared = half * half;
  // Beyond this distance from the image no splat pixel can fall inside it; a 1-pixel point
  // only ever covers its own pixel.
  const float reach = size == 1 ? 0.0f : half + 2.0f;
  const int width = camera.width, height = camera.height;
  std::uint8_t* rgb = target.color.rgb.data();
  float* depth = target.depth.data();

  auto colour_of = [&](std::size_t i) -> Rgb8 {
    if (!marked.empty() && marked[i]) return settings.mark_color;
    const Rgb8 base = points.has_colors() ? points.colors[i] : settings.material.base_color;
    if (!lit) return base;
    // Towards the eye along the viewing ray; for an orthographic camera, against the view.
    const Vec3d to_eye = direction_to_camera(camera, to_double(points.positions[i]));
    const Vec3d to_light = settings.light.headlight ? to_eye : settings.light.direction;
    return shade(base, to_double(points.normals[i]), to_eye, to_light, settings.material,
                 settings.light.intensity);
  };

  // Two passes: the depth test first, recording which point won each pixel, then one shading
  // per won pixel. Shading every point that only wins for a while (as a one-pass renderer does)
  // costs several times more on dense clouds, and interleaving it with the depth buffer's cache
  // misses stalls both. The result is the same: each pixel shows its final winner.
  std::vector<std::uint32_t> winner(target.depth.size(), kNoWinner);
  for (std::size_t i = 0; i < n; ++i) {
    if (!mask.empty() && !mask[i]) continue;
    ProjectedPoint q;
    if (!project_point(proj, width, height, points.positions[i], reach, q)) continue;
    const int x0 = splat_start(q.u, q.px, size);
    const int y0 = splat_start(q.v, q.py, size);
    const int x_begin = std::max(x0, 0), x_end = std::min(x0 + size, width);
    const int y_begin = std::max(y0, 0), y_end = std::min(y0 + size, height);
    for (int y = y_begin; y < y_end; ++y) {
      int row_begin = x_begin, row_end = x_end;
      if (disk) {
        // The disk's pixels in a row are one run; finding its ends first keeps the pixel loop
        // free of a data-dependent branch.
        const float dy = static_cast<float>(y) + 0.5f - q.v;
        const float dy_squared = dy * dy;
        auto inside = [&](int x) {
          const float dx = static_cast<float>(x) + 0.5f - q.u;
          return dx * dx + dy_squared <= radius_squared;
        };
        while (row_begin < row_end && !inside(row_begin)) ++row_begin;
        while (row_end > row_begin && !inside(row_end - 1)) --row_end;
      }
      const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(width);
      for (int x = row_begin; x < row_end; ++x) {
        const std::size_t pixel = row + static_cast<std::size_t>(x);
        // Strictly nearer wins, so of two points at the same depth the first drawn stays.
        if (settings.depth_test && !(q.depth < depth[pixel])) continue;
        depth[pixel] = q.depth;
        winner[pixel] = static_cast<std::uint32_t>(i);
      }
    }
  }

  std::uint32_t last = kNoWinner;
  Rgb8 colour;
  for (std::size_t pixel = 0; pixel < winner.size(); ++pixel) {
    const std::uint32_t w = winner[pixel];
    if (w == kNoWinner) continue;
    if (w != last) {  // a splat's pixels in a row share one shading
      colour = colour_of(w);
      last = w;
    }
    rgb[3 * pixel] = colour.r;
    rgb[3 * pixel + 1] = colour.g;
    rgb[3 * pixel + 2] = colour.b;
  }
}

Image render_points(const Camera& camera, const PointsView& points, std::span<const std::uint8_t> mask,
                    const RenderSettings& settings, std::span<const std::uint8_t> marked) {
  Framebuffer fb = make_framebuffer(camera, settings.background);
  draw_points(fb, camera, points, mask, settings, marked);
  return std::move(fb.color);
}

}  // namespace pointvis
