// A nanoflann KD-tree over a span of points, without copying them. Private to the library.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include <nanoflann.hpp>

#include "pointvis/vec.h"

namespace pointvis::detail {

/// nanoflann's dataset interface over caller-owned positions; the span must outlive the tree.
struct PointSpanAdaptor {
  std::span<const Vec3f> points;

  std::size_t kdtree_get_point_count() const { return points.size(); }
  float kdtree_get_pt(std::uint32_t index, std::size_t dim) const {
    const Vec3f& p = points[index];
    return dim == 0 ? p.x : (dim == 1 ? p.y : p.z);
  }
  // false: let nanoflann compute the bounding box itself.
  template <class BoundingBox>
  bool kdtree_get_bbox(BoundingBox&) const {
    return false;
  }
};

/// Squared distances in float, indices as uint32 (half the memory of size_t for big clouds).
using PointKdTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, PointSpanAdaptor, float, std::uint32_t>,
                                        PointSpanAdaptor, 3, std::uint32_t>;

}  // namespace pointvis::detail
