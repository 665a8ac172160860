#include "pointvis/point_cloud.h"

#include <algorithm>
#include <limits>

#include "pointvis/error.h"

namespace pointvis {

void validate_point_cloud(const PointsView& points, const std::string& source) {
  const auto n = points.positions.size();
  auto where = [&](std::size_t i) {
    ErrorLocation w;
    w.file = source;
    w.element = static_cast<std::int64_t>(i);
    w.element_name = "point";
    return w;
  };
  if (!points.normals.empty() && points.normals.size() != n)
    throw_bad_input(in_file(source), std::to_string(points.normals.size()) + " normals for " + std::to_string(n) +
                                  " points; expected one normal per point or none");
  if (!points.colors.empty() && points.colors.size() != n)
    throw_bad_input(in_file(source), std::to_string(points.colors.size()) + " colors for " + std::to_string(n) +
                                  " points; expected one color per point or none");
  for (std::size_t i = 0; i < n; ++i)
    if (!is_finite(points.positions[i]))
      throw_bad_input(where(i), "position is NaN or infinite; expected finite coordinates");
  for (std::size_t i = 0; i < points.normals.size(); ++i) {
    const Vec3f nn = points.normals[i];
    if (!is_finite(nn)) throw_bad_input(where(i), "normal is NaN or infinite; expected a finite vector");
    if (nn.x == 0 && nn.y == 0 && nn.z == 0)
      throw_bad_input(where(i), "normal has zero length; expected a direction");
  }
}

Bounds bounding_box(std::span<const Vec3f> positions) {
  constexpr float inf = std::numeric_limits<float>::infinity();
  Bounds b{{inf, inf, inf}, {-inf, -inf, -inf}};
  for (const Vec3f& p : positions) {
    b.min = {std::min(b.min.x, p.x), std::min(b.min.y, p.y), std::min(b.min.z, p.z)};
    b.max = {std::max(b.max.x, p.x), std::max(b.max.y, p.y), std::max(b.max.z, p.z)};
  }
  return b;
}

}  // namespace pointvis
