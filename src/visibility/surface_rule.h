// Internal: what compute_visibility and compute_visible_mask share, so that the readable pipeline
// and the fast one cannot drift apart: the input checks and surface mode's constants and tolerance.
#pragma once

#include <algorithm>
#include <cmath>

#include "pointvis/visibility.h"

namespace pointvis {

// Surface mode's constants, in units of the median nearest-neighbour spacing or of one pixel's
// footprint. Chosen with `pointvis eval` (docs/accuracy.md) on Spot (20k points, 512^2) and the
// small dragon (100k points, 1024^2), 6 views each: splat radius 1, 1.5, 2, 2.5 x spacing and
// tolerance 2..7.5 x spacing; 2 and 5 gave the best mean F1 on both (0.987 and 0.959).
inline constexpr double kSurfaceSplatRadius = 2.0;
inline constexpr double kSurfaceToleranceSpacings = 5.0;
inline constexpr double kSurfaceTolerancePixels = 3.75;

/// Throws for a bad camera or settings (bad_argument) and attribute arrays of the wrong length
/// (bad_input); compute_visibility's documented checks.
void check_visibility_inputs(const Camera& camera, const PointsView& points, const VisibilitySettings& settings);

/// settings.point_spacing, or the estimate over `positions` when it is 0.
inline double spacing_for(const VisibilitySettings& s, std::span<const Vec3f> positions) {
  return s.point_spacing > 0 ? s.point_spacing : estimate_point_spacing(positions);
}

/// How far behind the front surface of its pixel a point at `depth` may lie and still count as on
/// it (VisibilitySettings::surface_tolerance). `f` = min(fx, fy).
struct SurfaceTolerance {
  double fixed = 0;  ///< settings.surface_tolerance
  double spacing = 0;
  double f = 1;
  bool orthographic = false;
  TowardsCamera towards;

  /// The tolerance before the angle widening: what it is without normals.
  double base(float depth) const {
    // One pixel's footprint on the surface: depth / f world units (1 / f for orthographic).
    const double footprint = orthographic ? 1.0 / f : depth / f;
    return fixed > 0 ? fixed : std::max(kSurfaceToleranceSpacings * spacing, kSurfaceTolerancePixels * footprint);
  }

  double operator()(float depth, Vec3f position, const Vec3f* normal) const {
    double tol = base(depth);
    if (normal && is_usable_normal(*normal)) {  // a zero or NaN normal: "no normal" (PointCloud)
      // A surface seen at a grazing angle spans more depth within one pixel.
      const Vec3f v = normalize(towards(position));
      const double c = std::abs(dot(v, normalize(*normal)));
      tol /= std::max(c, 0.25);
    }
    return tol;
  }
};

inline SurfaceTolerance surface_tolerance_rule(const Camera& camera, const VisibilitySettings& s, double spacing) {
  return {s.surface_tolerance, spacing, std::min(camera.fx, camera.fy), camera.projection == Projection::orthographic,
          towards_camera(camera)};
}

}  // namespace pointvis
