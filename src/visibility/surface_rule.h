// Internal: what compute_visibility and compute_visible_mask share, so that the readable pipeline
// and the fast one cannot drift apart: the input checks and surface mode's constants and tolerance.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "core/median.h"
#include "pointvis/visibility.h"

namespace pointvis {

// Surface mode's constants, in units of the median nearest-neighbour spacing or of one pixel's
// footprint. Chosen with `pointvis eval` (docs/accuracy.md) on Spot (20k points, 512^2) and the
// small dragon (100k points, 1024^2), 6 views each: splat radius 1, 1.5, 2, 2.5 x spacing and
// tolerance 2..7.5 x spacing; 2 and 5 gave the best mean F1 on both (0.987 and 0.959).
inline constexpr double kSurfaceSplatRadius = 2.0;
inline constexpr double kSurfaceToleranceSpacings = 5.0;
inline constexpr double kSurfaceTolerancePixels = 3.75;
// The spacing term where the cloud's thickness is known (VisibilitySettings::point_thickness:
// normals the library estimated, or a cloud with normals measured as noisy): there the thickness
// floor below holds the noise, and 5 spacings let surfaces lying just behind a nearer one pass,
// the far side of a fold, a floor just behind an object standing on it. Measured with
// bench/accuracy/run.py on the 36 cases (docs/accuracy.md, "The angle widening held to the
// front's own on 2026-12-25"), chosen on the training cases, with the widening held to the front's
// in the first test (mask_rules.h, front_surface_cos): 3 spacings gained +0.0092 on them
// (ground-a-no-normals +0.0032, dragon-outliers-0.01 +0.0032, dragon-noise-0.01 +0.0019), 3.5
// +0.0078, 2.5 +0.0071; alone, on all 36, +0.0178 (dragon-no-normals +0.0032, ground-b-no-normals
// +0.0026), none down by more than 0.0002. With given normals and no thickness, 3 spacings cost the
// clean spot, teapot and cow 0.0006-0.0033 while the dragon gained, 4 still cost the teapot
// 0.0013: their term stays at 5.
inline constexpr double kSurfaceToleranceSpacingsWithThickness = 3.0;
// The tolerance's floor where the cloud's local thickness is known (VisibilitySettings::
// point_thickness, the rms distance of a point's neighbourhood from its fitted plane): the front
// surface of a pixel is the nearest of many noisy points, about 2 standard deviations in front
// of the surface, and a point on it lies up to about 2 behind, so the band spans 4. Chosen with
// `pointvis eval` on the training cases of bench/accuracy/manifest.json (docs/accuracy.md). Not
// widened at grazing angles (below): on a noisy cloud the estimated normals of a silhouette are
// the least reliable, and there a widened band let the first points of the far side through
// (bunny with 0.5 % noise, tests/eval/accuracy_regression_test.cpp: F1 0.875 -> 0.883).
// VisibilitySettings::typical_thickness_band widens the floor where the point's thickness is the
// cloud's typical (see there; docs/accuracy.md, "Noisy layers on 2026-12-24").
inline constexpr double kSurfaceToleranceThickness = 4.0;
// The typical thickness band grows with the pixel footprint over the point's spacing, up to this
// factor (VisibilitySettings::typical_thickness_band). Measured on the 20 accuracy cases with
// estimated normals (docs/accuracy.md, "Noisy layers on 2026-12-24"): the square root of the ratio
// gained 0.0073, the ratio itself 0.0131 with a limit of 2 and 0.0125 with 3 (fused-b -0.0007).
inline constexpr double kTypicalBandCrowding = 2.0;
// A point's own spacing (VisibilitySettings::point_spacings, from its k nearest: normals estimated
// by the library, or given normals on an unevenly sampled cloud) is held to this many times the
// cloud's: an outlier that is not isolated, or a point at the rim of a sparse part, has its nearest
// far away, and its splat, as wide, would cover the surface in front of it. Measured on the 20
// accuracy cases with estimated normals (docs/accuracy.md, "Spacing per point on 2026-12-24"):
// +0.0242 (cow-outliers-0.01 0.9355 -> 0.9524, dragon-outliers-0.01 0.9403 -> 0.9478), none down
// by more than 0.0005 (lidar-a, lidar-b); held from below to the cloud's too, +0.0331 but lidar-b
// -0.0062 and real-rgbd -0.0008 (dense near ranges lose their own, smaller splats). With given
// normals it is held from below as well (uneven_spacing.cpp).
inline constexpr double kMaxSpacingOverCloud = 4.0;
// The angle widening's limit: 1 / |cos| up to 1 / kSurfaceMinCos.
inline constexpr double kSurfaceMinCos = 0.25;
// The same where the thickness is known (kSurfaceToleranceSpacingsWithThickness): 3 spacings / 0.15
// is the 5 / 0.25 of the rule before, so a surface seen within 9 degrees of edge-on keeps its band.
// With 0.25, a noisy floor seen from 3 degrees lost its far points (test ComputeVisibility.
// SurfaceModeSeesANoisyFloorAtAGrazingAngleButNotBehindTheBallOnIt: floor recall 0.674 -> 0.511);
// with 0.15, 0.671, and lidar-b 0.9684 -> 0.9703 (its lowest view 0.9352 -> 0.9449) where 0.25
// gave 0.9685 (0.9336), the 36 cases +0.0475 against +0.0497 (docs/accuracy.md, "The angle
// widening held to the front's own on 2026-12-25").
inline constexpr double kSurfaceMinCosWithThickness = 0.15;

/// Throws for a bad camera or settings (bad_argument) and attribute arrays of the wrong length
/// (bad_input); compute_visibility's documented checks.
void check_visibility_inputs(const Camera& camera, const PointsView& points, const VisibilitySettings& settings);

/// settings.point_spacing, or the estimate over `positions` when it is 0.
inline double spacing_for(const VisibilitySettings& s, std::span<const Vec3f> positions) {
  return s.point_spacing > 0 ? s.point_spacing : estimate_point_spacing(positions, kSpacingSamples, kSpacingSeed, s.threads);
}

/// The spacing point i's splat and tolerance scale with: its own (settings.point_spacings) where
/// given and positive, else the cloud's.
inline double spacing_of(std::span<const float> spacings, double cloud_spacing, std::size_t i) {
  return !spacings.empty() && spacings[i] > 0 ? static_cast<double>(spacings[i]) : cloud_spacing;
}

/// Whether surface mode splats the back points in view too, not only the candidates: where the
/// normals' signs are a guess. That is the case the pipeline flags by giving point_thickness with
/// normals it estimated (normals_for_visibility): a back point still marks where a surface is, so
/// where a wrong sign removed front points, their disks keep what lies behind from showing
/// through the hole; a true back point lies behind the front surface and changes nothing but just
/// past a silhouette (mask_rules.h, past_a_splat_edge). Given normals are trusted: their back
/// points are not splatted (it would cost about 70 % more time per view). Streamed runs
/// (stream.h), which ignore point_thickness, never splat them.
inline bool splats_back_points(const VisibilitySettings& s, bool has_normals) {
  return has_normals && s.stages.back_points && !s.point_thickness.empty();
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
  /// settings.thickness_median, worked out where it was 0 (with `thickness` only): the most
  /// thickness a silhouette's reach grows with (mask_rules.h, past_a_splat_edge).
  double thickness_median = 0;
  double typical_band = 0;  ///< settings.typical_thickness_band

  /// One pixel's footprint on the surface at `depth`: depth / f world units (1 / f for
  /// orthographic).
  double footprint(float depth) const { return orthographic ? 1.0 / f : depth / f; }
  /// Point i's thickness held to the cloud's median (a NaN thickness stays NaN): its noise, without
  /// the spikes of silhouettes and thin parts. The silhouette walk and the typical band use it.
  double typical_thickness(std::size_t i) const {
    return std::min(static_cast<double>(thickness[i]), thickness_median);
  }

  /// The least |cos| the angle widening takes (1 / min_cos() is the most it widens): less where
  /// the thickness is known, whose spacing term is smaller.
  double min_cos() const {
    return fixed > 0 || thickness.empty() ? kSurfaceMinCos : kSurfaceMinCosWithThickness;
  }
  /// The part of point i's tolerance that the angle widening scales: the fixed tolerance, or the
  /// spacing and pixel footprint terms.
  double widened_part(float depth, std::size_t i) const {
    if (fixed > 0) return fixed;
    const double spacings_term = thickness.empty() ? kSurfaceToleranceSpacings : kSurfaceToleranceSpacingsWithThickness;
    return std::max(spacings_term * spacing_of(spacings, spacing, i), kSurfaceTolerancePixels * footprint(depth));
  }
  /// The thickness floor of point i (0 without thickness or with a fixed tolerance), which the
  /// angle does not widen: kSurfaceToleranceThickness of its thickness, and typical_band (more
  /// where the points are denser than the pixels) of the smaller of its thickness and the cloud's
  /// median.
  double thickness_floor(float depth, std::size_t i) const {
    if (fixed > 0 || thickness.empty()) return 0;
    // Denser on screen than a point per pixel footprint, more noisy points compete for each
    // pixel's front, which then lies farther in front of the surface.
    const double point_spacing = spacing_of(spacings, spacing, i);
    const double crowding =
        point_spacing > 0 ? std::clamp(footprint(depth) / point_spacing, 1.0, kTypicalBandCrowding) : 1.0;
    return std::max(kSurfaceToleranceThickness * static_cast<double>(thickness[i]),
                    typical_band * crowding * typical_thickness(i));
  }

  /// The tolerance of point i before the angle widening: what it is without normals.
  double base(float depth, std::size_t i) const {
    // A NaN thickness loses the comparison and is ignored.
    return std::max(widened_part(depth, i), thickness_floor(depth, i));
  }

  /// Point i's tolerance. `front_cos`: where the caller measured the slope of the front surface the
  /// point is tested against, the |cos| of that surface's angle to the ray (front_surface_cos in
  /// mask_rules.h), else 0: the widening is held to that surface's own.
  double operator()(float depth, std::size_t i, Vec3f position, const Vec3f* normal, double front_cos = 0) const {
    if (!normal || !is_usable_normal(*normal)) return base(depth, i);  // a zero or NaN normal: "no normal" (PointCloud)
    return widened(depth, i, std::max(cos_to_ray(position, *normal), front_cos));
  }
  /// |cos| of the angle between a (usable) normal and the ray from `position` to the eye.
  double cos_to_ray(Vec3f position, Vec3f normal) const {
    return static_cast<double>(std::abs(dot(normalize(towards(position)), normalize(normal))));
  }
  /// Point i's tolerance with normals, for a surface at |cos| `c` to the ray. A surface seen at a
  /// grazing angle spans more depth within one pixel. That is the front's surface where the point
  /// lies on it; a point of a grazing surface behind a front seen face-on (a floor just behind the
  /// object standing on it) lies on another, and gets no more (operator()'s front_cos).
  double widened(float depth, std::size_t i, double c) const {
    return std::max(widened_part(depth, i) / std::max(c, min_cos()), thickness_floor(depth, i));
  }
};

inline SurfaceTolerance surface_tolerance_rule(const Camera& camera, const VisibilitySettings& s, double spacing) {
  const double median = s.point_thickness.empty() || s.thickness_median > 0 ? s.thickness_median
                                                                           : detail::median_of_positive(s.point_thickness);
  return {s.surface_tolerance, spacing, std::min(camera.fx, camera.fy), camera.projection == Projection::orthographic,
          towards_camera(camera), s.point_thickness, s.point_spacings, median, s.typical_thickness_band};
}

}  // namespace pointvis
