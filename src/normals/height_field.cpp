// A neighbourhood's plane and quadratic height field (height_field.h).
#include "normals/height_field.h"

namespace pointvis::detail {

HeightField neighbourhood_plane(std::span<const Vec3f> points, const std::uint32_t* idx, std::size_t f) {
  HeightField field;
  for (std::size_t j = 0; j < f; ++j) field.mean += to_eigen(points[idx[j]]);
  field.mean /= static_cast<double>(f);
  Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
  for (std::size_t j = 0; j < f; ++j) {
    const Eigen::Vector3d d = to_eigen(points[idx[j]]) - field.mean;
    c += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(c);
  field.normal = eigen.eigenvectors().col(0);
  field.v = eigen.eigenvectors().col(1);
  field.u = eigen.eigenvectors().col(2);
  field.smallest = eigen.eigenvalues()(0);
  field.middle = eigen.eigenvalues()(1);
  return field;
}

void fit_heights(HeightField& field, std::span<const Vec3f> points, const std::uint32_t* idx, std::size_t f) {
  Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  for (std::size_t j = 0; j < f; ++j) {
    const Eigen::Vector3d d = to_eigen(points[idx[j]]) - field.mean;
    const double x = d.dot(field.u), y = d.dot(field.v);
    Eigen::Matrix<double, 6, 1> row;
    row << x * x, x * y, y * y, x, y, 1;
    a += row * row.transpose();
    b += row * d.dot(field.normal);
  }
  field.terms = a.ldlt().solve(b);
}

}  // namespace pointvis::detail
