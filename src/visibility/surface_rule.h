// Internal: what compute_visibility and compute_visible_mask share, so that the readable pipeline
// and the fast one cannot drift apart: the input checks and surface mode's constants and tolerance.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "pointvis/visibility.h"

namespace pointvis {

// Surface mode's constants, in units of the median nearest-neighbour spacing or of one pixel's
// footprint. Chosen with `pointvis eval` (docs/accuracy.md) on Spot (20k points, 512^2) and the
// small dragon (100k points, 1024^2), 6 views each: splat radius 1, 1.5, 2, 2.5 x spacing and
// tolerance 2..7.5 x spacing; 2 and 5 gave the best mean F1 on both (0.987 and 0.959).
inline constexpr double kSurfaceSplatRadius = 2.0;
inline constexpr double kSurfaceToleranceSpacings = 5.0;
inline constexpr double kSurfaceTolerancePixels = 3.75;
// The tolerance's floor where the cloud's local thickness is known (VisibilitySettings::
// point_thickness, the rms distance of a point's neighbourhood from its fitted plane): the front
// surface of a pixel is the nearest of many noisy points, about 2 standard deviations in front
// of the surface, and a point on it lies up to about 2 behind, so the band spans 4. Chosen with
// `pointvis eval` on the training cases of bench/accuracy/manifest.json (docs/accuracy.md).
inline constexpr double kSurfaceToleranceThickness = 4.0;
// The angle widening's limit: 1 / |cos| up to 1 / kSurfaceMinCos.
inline constexpr double kSurfaceMinCos = 0.25;

/// Throws for a bad camera or settings (bad_argument) and attribute arrays of the wrong length
/// (bad_input); compute_visibility's documented checks.
void check_visibility_inputs(const Camera& camera, const PointsView& points, const VisibilitySettings& settings);

/// settings.point_spacing, or the estimate over `positions` when it is 0.
inline double spacing_for(const VisibilitySettings& s, std::span<const Vec3f> positions) {
  return s.point_spacing > 0 ? s.point_spacing : estimate_point_spacing(positions);
}

/// The spacing point i's splat and tolerance scale with: its own (settings.point_spacings) where
/// given and positive, else the cloud's.
inline double spacing_of(std::span<const float> spacings, double cloud_spacing, std::size_t i) {
  return !spacings.empty() && spacings[i] > 0 ? static_cast<double>(spacings[i]) : cloud_spacing;
}

/// The world radius of a point's splat disk, in the float both paths use.
inline float splat_radius_for(double spacing) { return static_cast<float>(kSurfaceSplatRadius * spacing); }

/// How far behind the front surface of its pixel a point at `depth` may lie and still count as on
/// it (VisibilitySettings::surface_tolerance). `f` = min(fx, fy).
struct SurfaceTolerance {
  double fixed = 0;  ///< settings.surface_tolerance
  double spacing = 0;
  double f = 1;
  bool orthographic = false;
  TowardsCamera towards;
  std::span<const float> thickness;  ///< settings.point_thickness: per point, or empty
  std::span<const float> spacings;   ///< settings.point_spacings: per point, or empty

  /// The tolerance of point i before the angle widening: what it is without normals.
  double base(float depth, std::size_t i) const {
    if (fixed > 0) return fixed;
    // One pixel's footprint on the surface: depth / f world units (1 / f for orthographic).
    const double footprint = orthographic ? 1.0 / f : depth / f;
    const double tol = std::max(kSurfaceToleranceSpacings * spacing_of(spacings, spacing, i), kSurfaceTolerancePixels * footprint);
    // A NaN thickness loses the comparison and is ignored.
    return thickness.empty() ? tol : std::max(tol, kSurfaceToleranceThickness * static_cast<double>(thickness[i]));
  }

  double operator()(float depth, std::size_t i, Vec3f position, const Vec3f* normal) const {
    double tol = base(depth, i);
    if (normal && is_usable_normal(*normal)) {  // a zero or NaN normal: "no normal" (PointCloud)
      // A surface seen at a grazing angle spans more depth within one pixel.
      const Vec3f v = normalize(towards(position));
      const double c = std::abs(dot(v, normalize(*normal)));
      tol /= std::max(c, kSurfaceMinCos);
    }
    return tol;
  }
};

inline SurfaceTolerance surface_tolerance_rule(const Camera& camera, const VisibilitySettings& s, double spacing) {
  return {s.surface_tolerance, spacing, std::min(camera.fx, camera.fy), camera.projection == Projection::orthographic,
          towards_camera(camera), s.point_thickness, s.point_spacings};
}

}  // namespace pointvis
