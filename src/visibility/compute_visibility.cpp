// The pipeline: the paper's stages in its order (sections 2.4-2.6), plus surface mode.
#include <chrono>
#include <cmath>
#include <limits>

#include "core/elapsed_ms.h"
#include "core/projection.h"
#include "depth_key.h"
#include "splat_depth.h"
#include "mask_rules.h"
#include "surface_rule.h"
#include "pointvis/error.h"
#include "pointvis/visibility.h"

namespace pointvis {
namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

void check_visibility_inputs(const Camera& camera, const PointsView& points, const VisibilitySettings& s) {
  validate_camera(camera);
  if (points.has_normals() && points.normals.size() != points.size())
    throw_bad_input(ErrorLocation{}, std::to_string(points.normals.size()) + " normals for " + std::to_string(points.size()) +
                            " points; expected one per point or none");
  if (points.has_colors() && points.colors.size() != points.size())
    throw_bad_input(ErrorLocation{}, std::to_string(points.colors.size()) + " colors for " + std::to_string(points.size()) +
                            " points; expected one per point or none");
  if (points.size() >= kNoPoint) throw_bad_argument("more than 2^32 - 1 points in one view");
  if (s.stages.window && !s.stages.depth)
    throw_bad_argument("the window stage needs the depth stage (it filters the depth buffer)");
  if (s.mode == VisibilityMode::surface && !s.stages.depth)
    throw_bad_argument("surface mode needs the depth stage");
  if (!(std::isfinite(s.surface_tolerance) && s.surface_tolerance >= 0))
    throw_bad_argument("surface tolerance must be a finite number >= 0");
  if (!(std::isfinite(s.point_spacing) && s.point_spacing >= 0))
    throw_bad_argument("point spacing must be a finite number >= 0");
  if (!(std::isfinite(s.thickness_median) && s.thickness_median >= 0))
    throw_bad_argument("thickness median must be a finite number >= 0");
  if (!(std::isfinite(s.typical_thickness_band) && s.typical_thickness_band >= 0))
    throw_bad_argument("typical thickness band must be a finite number >= 0");
  if (!s.point_thickness.empty() && s.point_thickness.size() != points.size())
    throw_bad_argument(std::to_string(s.point_thickness.size()) + " point thicknesses for " + std::to_string(points.size()) +
                       " points; expected one per point or none");
  if (!s.point_spacings.empty() && s.point_spacings.size() != points.size())
    throw_bad_argument(std::to_string(s.point_spacings.size()) + " point spacings for " + std::to_string(points.size()) +
                       " points; expected one per point or none");
  if (s.threads < 0 || s.threads > 1024)
    throw_bad_argument("threads = " + std::to_string(s.threads) + "; expected 0 (all cores) to 1024");
}

std::vector<std::string> visibility_warnings(const PointsView& points, const VisibilitySettings& s) {
  std::vector<std::string> warnings;
  if (s.stages.back_points && !points.has_normals())
    warnings.push_back("the cloud has no normals: back-point removal (stage 1) skipped");
  return warnings;
}

VisibilityResult compute_visibility(const Camera& world_camera, const PointsView& world_points,
                                    const VisibilitySettings& s) {
  // A camera in world coordinates meets positions relative to the cloud's origin here, once.
  const LocalFrame local = in_local_frame(world_camera, world_points);
  const Camera& camera = local.camera;
  const PointsView& points = local.points;
  check_visibility_inputs(camera, points, s);
  const auto t_start = Clock::now();
  VisibilityResult r;
  const std::size_t n = points.size();
  r.stats.points_in = n;
  r.visible.assign(n, 1);

  // Points that cannot be seen at all: unusable (a NaN or infinite coordinate, PointCloud), behind
  // the camera or off the image. Counted apart so the stage counts add up to the input.
  const detail::ProjectionMatrix P = detail::projection_matrix(camera);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t pixel;
    float depth;
    if (!is_usable_position(points.positions[i])) {
      r.visible[i] = 0;
      ++r.stats.invalid_points;
    } else if (!detail::project_to_pixel(P, camera.width, camera.height, points.positions[i], pixel, depth)) {
      r.visible[i] = 0;
      ++r.stats.outside_view;
    }
  }

  // Surface mode splats the candidates, and with estimated normals the back points in view too
  // (surface_rule.h, splats_back_points).
  std::vector<std::uint8_t> in_view;
  if (s.mode == VisibilityMode::surface && splats_back_points(s, points.has_normals())) in_view = r.visible;
  auto t = Clock::now();
  r.warnings = visibility_warnings(points, s);
  if (s.stages.back_points && points.has_normals()) {
    // A zero or NaN normal ("no normal for this point") passes remove_back_points' test.
    r.stats.back_points = remove_back_points(camera, points.positions, points.normals, r.visible);
    for (const Vec3f& normal : points.normals) r.stats.points_without_normal += !is_usable_normal(normal);
  }
  r.stats.ms_back_points = ms_since(t);
  // Surface mode needs the candidates (in view, not back points) again after stage 2.
  std::vector<std::uint8_t> candidates;
  if (s.mode == VisibilityMode::surface) candidates = r.visible;

  if (s.stages.depth) {
    t = Clock::now();
    auto keys = build_depth_keys(camera, points.positions, r.visible);
    r.depth = depth_buffer_from_keys(camera.width, camera.height, keys);
    r.stats.depth_hidden = keep_depth_winners(r.depth, r.visible);
    r.stats.ms_depth = ms_since(t);
  }

  const bool want_fill = s.gaps == GapMode::fill || s.mode == VisibilityMode::surface;
  if (s.stages.window) {
    t = Clock::now();
    r.hidden_pixels = window_hidden_pixels(r.depth, s.window);
    r.window_hidden.assign(n, 0);
    for (std::size_t p = 0; p < r.hidden_pixels.size(); ++p)
      if (r.hidden_pixels[p]) {
        const std::uint32_t i = r.depth.point[p];
        r.window_hidden[i] = 1;
        r.visible[i] = 0;
        ++r.stats.window_hidden;
      }
    r.stats.ms_window = ms_since(t);
    if (want_fill) {
      t = Clock::now();
      r.inserted = fill_gaps(camera, r.depth, r.hidden_pixels, points, s.window, s.fill);
      r.stats.ms_fill = ms_since(t);
      if (s.gaps == GapMode::fill) r.stats.filled = r.inserted.positions.size();
    }
  }

  if (s.mode == VisibilityMode::surface) {
    t = Clock::now();
    // The front surface per pixel: the winner's depth, or the inserted point's where stage 3
    // found the winner to be seen through a gap (and +inf for a hidden pixel nobody filled,
    // which keeps the whole pixel hidden).
    // A hidden pixel beside a silhouette rather than in a gap keeps its winner as its front
    // (mask_rules.h, window_beside_a_silhouette), and is tested as a pixel stage 3 left alone.
    std::vector<float> front = r.depth.depth;
    std::vector<std::uint8_t> gap_pixels = r.hidden_pixels;
    const auto depth_at = [&](int x, int y) {
      return r.depth.depth[static_cast<std::size_t>(y) * static_cast<std::size_t>(camera.width) + static_cast<std::size_t>(x)];
    };
    for (std::size_t p = 0; p < gap_pixels.size(); ++p) {
      if (!gap_pixels[p]) continue;
      const int x = static_cast<int>(p % static_cast<std::size_t>(camera.width)), y = static_cast<int>(p / static_cast<std::size_t>(camera.width));
      if (window_beside_a_silhouette_at(depth_at, camera.width, camera.height, x, y, r.depth.depth[p], s.window))
        gap_pixels[p] = 0;
      else
        front[p] = -std::numeric_limits<float>::infinity();
    }
    for (std::size_t j = 0; j < r.inserted.pixel.size(); ++j)
      if (gap_pixels[r.inserted.pixel[j]])
        front[r.inserted.pixel[j]] = static_cast<float>(to_camera(camera, to_double(r.inserted.positions[j])).z);
    const double spacing = spacing_for(s, points.positions);
    if (spacing > 0) {
      std::vector<float> radii;
      if (!s.point_spacings.empty()) {
        radii.resize(n);
        for (std::size_t i = 0; i < n; ++i) radii[i] = splat_radius_for(spacing_of(s.point_spacings, spacing, i));
      }
      const std::vector<float> splat =
          splat_depth_buffer(camera, points.positions, in_view.empty() ? candidates : in_view, splat_radius_for(spacing), radii,
                             points.normals);
      for (std::size_t p = 0; p < front.size(); ++p) front[p] = std::min(front[p], splat[p]);
    }
    const SurfaceTolerance tolerance = surface_tolerance_rule(camera, s, spacing);
    for (std::size_t i = 0; i < n; ++i) {
      if (!candidates[i]) continue;
      // Winners of their pixel face the same test: a winner seen through a gap wider than the
      // window lies far behind the splatted front surface. So does a winner stage 3 hid, against
      // the point inserted in its pixel: on that front surface it is seen after all.
      const bool winner = r.visible[i] != 0;
      std::uint32_t pixel;
      float depth;
      if (!detail::project_to_pixel(P, camera.width, camera.height, points.positions[i], pixel, depth)) continue;
      const float winner_depth = !gap_pixels.empty() && gap_pixels[pixel] ? std::numeric_limits<float>::quiet_NaN()
                                                                                     : r.depth.depth[pixel];
      const bool seen = on_visible_surface(tolerance, depth, front.data(), camera.width, camera.height, pixel,
                                           [&] { return pixel_winner(points, winner_depth, r.depth.point[pixel]); }, i,
                                           points.positions[i],
                                           points.has_normals() ? &points.normals[i] : nullptr);
      r.visible[i] = seen;
      if (seen && !winner) ++r.stats.surface_added;
      if (!seen && winner) ++r.stats.surface_removed;
    }
    r.stats.ms_surface = ms_since(t);
  }

  for (std::uint8_t v : r.visible) r.stats.visible += v;
  r.stats.ms_total = ms_since(t_start);
  return r;
}

}  // namespace pointvis
