// Internal: a neighbourhood as a surface with its curvature: its principal plane and a quadratic
// height field over it, least squares. Shared by the layer thickness (the spread of the points
// about the field: layer_thickness.cpp) and the surface fit of noisy clouds (each point moved
// onto the field: surface_positions.cpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include <Eigen/Dense>

#include "pointvis/point_cloud.h"

namespace pointvis::detail {

struct HeightField {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  /// The principal axes: `normal` the smallest, `u` the largest, `v` the middle one.
  Eigen::Vector3d normal = Eigen::Vector3d::Zero(), u = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
  /// The covariance's eigenvalues along `normal` and `v` (the smallest two, ascending).
  double smallest = 0, middle = 0;
  /// Height over the plane as a x^2 + b xy + c y^2 + d x + e y + g, x and y along u and v from
  /// `mean` (zero until fit_heights).
  Eigen::Matrix<double, 6, 1> terms = Eigen::Matrix<double, 6, 1>::Zero();

  /// How far p lies from the field along `normal` (positive on the normal's side).
  double offset(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - mean;
    const double x = d.dot(u), y = d.dot(v);
    Eigen::Matrix<double, 6, 1> row;
    row << x * x, x * y, y * y, x, y, 1;
    return d.dot(normal) - row.dot(terms);
  }
};

inline Eigen::Vector3d to_eigen(Vec3f p) { return {p.x, p.y, p.z}; }

/// The plane of points[idx[0]], ..., points[idx[f - 1]]: their mean and the principal axes of their
/// covariance about it (terms still zero). f >= 1.
HeightField neighbourhood_plane(std::span<const Vec3f> points, const std::uint32_t* idx, std::size_t f);

/// Fits `field`'s height terms to the same points.
void fit_heights(HeightField& field, std::span<const Vec3f> points, const std::uint32_t* idx, std::size_t f);

}  // namespace pointvis::detail
