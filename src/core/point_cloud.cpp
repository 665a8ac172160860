#include "pointvis/point_cloud.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "pointvis/error.h"
#include "pointvis/visibility.h"

namespace pointvis {

void validate_point_cloud(const PointsView& points, const std::string& source) {
  const auto n = points.positions.size();
  if (!points.normals.empty() && points.normals.size() != n)
    throw_bad_input(in_file(source), std::to_string(points.normals.size()) + " normals for " + std::to_string(n) +
                                  " points; expected one normal per point or none");
  if (!points.colors.empty() && points.colors.size() != n)
    throw_bad_input(in_file(source), std::to_string(points.colors.size()) + " colors for " + std::to_string(n) +
                                  " points; expected one color per point or none");
}

std::vector<Rgb8> colors_from_numbers(std::span<const double> rgb, ColorRange range, const std::string& source) {
  if (rgb.size() % 3 != 0)
    throw_bad_argument("colors_from_numbers: " + std::to_string(rgb.size()) + " numbers; expected three per point");
  if (range == ColorRange::automatic)
    range = std::all_of(rgb.begin(), rgb.end(), [](double v) { return v >= 0 && v <= 1; }) ? ColorRange::unit
                                                                                          : ColorRange::byte;
  const double top = range == ColorRange::unit ? 1.0 : 255.0;
  const double scale = range == ColorRange::unit ? 255.0 : 1.0;
  std::vector<Rgb8> out(rgb.size() / 3);
  for (std::size_t i = 0; i < out.size(); ++i) {
    std::uint8_t channel[3];
    for (std::size_t c = 0; c < 3; ++c) {
      const double v = rgb[3 * i + c];
      if (!(v >= 0 && v <= top)) {
        const ErrorLocation where = at_element(source, "point", static_cast<std::int64_t>(i));
        char value[32];
        std::snprintf(value, sizeof value, "%g", v);
        throw_bad_input(where, std::string("colour ") + "rgb"[c] + " is " + value + "; expected " +
                                   (range == ColorRange::unit ? "a number in [0, 1]"
                                                              : "a number in [0, 255]"));
      }
      channel[c] = static_cast<std::uint8_t>(std::lround(v * scale));
    }
    out[i] = {channel[0], channel[1], channel[2]};
  }
  return out;
}

Vec3d choose_origin(std::span<const Vec3d> world) {
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (const Vec3d& p : world) {
    const double v[3] = {p.x, p.y, p.z};
    for (int k = 0; k < 3; ++k)
      if (std::isfinite(v[k])) {
        lo[k] = std::min(lo[k], v[k]);
        hi[k] = std::max(hi[k], v[k]);
      }
  }
  double origin[3] = {0, 0, 0};
  for (int k = 0; k < 3; ++k) {
    if (!(lo[k] <= hi[k])) continue;  // no finite coordinate
    const double magnitude = std::max(std::fabs(lo[k]), std::fabs(hi[k]));
    if (magnitude > kLocalCoordinateLimit && hi[k] - lo[k] < magnitude) origin[k] = std::floor(lo[k]);
  }
  return {origin[0], origin[1], origin[2]};
}

std::vector<Vec3f> positions_relative_to(std::span<const Vec3d> world, Vec3d origin, const std::string& source) {
  constexpr double kFloatMax = std::numeric_limits<float>::max();
  std::vector<Vec3f> out(world.size());
  for (std::size_t i = 0; i < world.size(); ++i) {
    const Vec3d local = world[i] - origin;
    for (double v : {local.x, local.y, local.z})
      if (std::isfinite(v) && std::fabs(v) > kFloatMax) {
        const ErrorLocation where = at_element(source, "point", static_cast<std::int64_t>(i));
        char value[32];
        std::snprintf(value, sizeof value, "%g", v);
        throw_bad_input(where, std::string("coordinate ") + value + " does not fit a 32-bit float; expected a smaller value");
      }
    out[i] = to_float(local);
  }
  return out;
}

void validate_mesh_vertices(std::span<const Vec3f> positions, const std::string& source) {
  for (std::size_t i = 0; i < positions.size(); ++i)
    if (!is_usable_position(positions[i])) {
      const ErrorLocation where = at_element(source, "vertex", static_cast<std::int64_t>(i));
      throw_bad_input(where, "position is NaN or infinite; expected finite coordinates for a mesh's vertices");
    }
}

void validate_mesh(const Mesh& mesh, const std::string& source) {
  const std::size_t vertex_count = mesh.positions.size();
  const auto per_vertex = [&](std::size_t count, const char* what) {
    if (count != 0 && count != vertex_count)
      throw_bad_input(in_file(source), std::to_string(count) + " " + what + " for " + std::to_string(vertex_count) +
                                           " vertices; expected one per vertex or none");
  };
  per_vertex(mesh.normals.size(), "normals");
  per_vertex(mesh.colors.size(), "colors");
  validate_mesh_vertices(mesh.positions, source);
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (std::uint32_t corner : mesh.triangles[t])
      if (corner >= vertex_count)
        throw_bad_input(at_element(source, "triangle", static_cast<std::int64_t>(t)),
                        "vertex index " + std::to_string(corner) + " is out of range; the mesh has " +
                            std::to_string(vertex_count) + " vertices");
}

Bounds bounding_box(std::span<const Vec3f> positions) {
  constexpr float inf = std::numeric_limits<float>::infinity();
  Bounds b{{inf, inf, inf}, {-inf, -inf, -inf}};
  for (const Vec3f& p : positions) {
    if (!is_usable_position(p)) continue;
    b.min = {std::min(b.min.x, p.x), std::min(b.min.y, p.y), std::min(b.min.z, p.z)};
    b.max = {std::max(b.max.x, p.x), std::max(b.max.y, p.y), std::max(b.max.z, p.z)};
  }
  return b;
}

LocalFrame in_local_frame(const Camera& world_camera, const PointsView& points) {
  LocalFrame local{world_camera, points};
  if (points.origin.x != 0 || points.origin.y != 0 || points.origin.z != 0)
    local.camera = camera_relative_to(world_camera, points.origin);
  local.points.origin = {};
  return local;
}

}  // namespace pointvis
