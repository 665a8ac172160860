// A neighbourhood's plane and quadratic height field (height_field.h).
#include "normals/height_field.h"

namespace pointvis::detail {

HeightField neighbourhood_plane(std::span<const Vec3f> points, const std::uint32_t* idx, std::size_t f) {
  HeightField field;
  for (std::size_t j = 0; j < f; ++j) field.mean += to_eigen(points[idx[j]]);
  field.mean /= static_cast<double>(f);
  // The covariance's 6 distinct entries, each summed as the full outer product sums it (the same
  // products in the same order, so the same bits): half the work of c += d d^T.
  double xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;
  for (std::size_t j = 0; j < f; ++j) {
    const Eigen::Vector3d d = to_eigen(points[idx[j]]) - field.mean;
    xx += d.x() * d.x();
    xy += d.y() * d.x();
    xz += d.z() * d.x();
    yy += d.y() * d.y();
    yz += d.z() * d.y();
    zz += d.z() * d.z();
  }
  Eigen::Matrix3d c;
  c << xx, xy, xz, xy, yy, yz, xz, yz, zz;
  // Eigen's closed form rather than its QR iterations: measured, `pointvis visible` on 10^6 noisy
  // dragon points 12.4 -> 11.9 s of CPU (before the shared fits of surface_positions.cpp), the same
  // masks there and on the clean dragon, the accuracy cases the same (docs/accuracy.md, 2026-12-24).
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
  eigen.computeDirect(c);
  field.normal = eigen.eigenvectors().col(0);
  field.v = eigen.eigenvectors().col(1);
  field.u = eigen.eigenvectors().col(2);
  field.smallest = eigen.eigenvalues()(0);
  field.middle = eigen.eigenvalues()(1);
  return field;
}

void fit_heights(HeightField& field, std::span<const Vec3f> points, const std::uint32_t* idx, std::size_t f) {
  // The normal equations' upper triangle, each entry summed as a += row row^T sums it (the same
  // products in the same order, so the same bits), then mirrored: 21 products a point, not 36.
  double upper[21] = {};
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  for (std::size_t j = 0; j < f; ++j) {
    const Eigen::Vector3d d = to_eigen(points[idx[j]]) - field.mean;
    const double x = d.dot(field.u), y = d.dot(field.v);
    const double row[6] = {x * x, x * y, y * y, x, y, 1};
    for (int c = 0, e = 0; c < 6; ++c)
      for (int r = 0; r <= c; ++r, ++e) upper[e] += row[r] * row[c];
    const double h = d.dot(field.normal);
    for (int r = 0; r < 6; ++r) b(r) += row[r] * h;
  }
  Eigen::Matrix<double, 6, 6> a;
  for (int c = 0, e = 0; c < 6; ++c)
    for (int r = 0; r <= c; ++r, ++e) a(r, c) = a(c, r) = upper[e];
  field.terms = a.ldlt().solve(b);
}

}  // namespace pointvis::detail
