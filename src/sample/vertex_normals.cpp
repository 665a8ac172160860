// Mesh vertices as points (paper section 2.2: "the point data are all obtained from polygon
// meshes"). The paper does not say how its vertex normals were made; area weighting is the usual
// choice and needs no neighbourhood radius, unlike the paper's 4-neighbour formula for raw points.
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/sample.h"

namespace pointvis {

namespace {

// Vertices with no normal of their own (on no triangle, or only on triangles whose normals cancel,
// as on the dragon's double-sided patches) take the normal of the nearest vertex that has one:
// they are scanner samples lying on the surface next to it. The paper's 100,250-point dragon is
// every vertex of dragon_vrip_res2, these included. Brute force over the vertices with normals:
// such vertices are few (480 of the dragon's 100,250), and a mesh with none at all is an error.
void borrow_nearest_normals(const Mesh& mesh, std::vector<Vec3f>& normals) {
  std::vector<std::size_t> missing, donors;
  for (std::size_t i = 0; i < normals.size(); ++i)
    (normals[i].x == 0 && normals[i].y == 0 && normals[i].z == 0 ? missing : donors).push_back(i);
  if (missing.empty()) return;
  if (donors.empty())
    throw_bad_input(in_file("<mesh>"), "no vertex has a normal (no triangle of positive area); expected a surface");
  for (std::size_t i : missing) {
    const Vec3f p = mesh.positions[i];
    double best = std::numeric_limits<double>::infinity();
    std::size_t nearest = donors.front();
    for (std::size_t j : donors) {
      const Vec3f d = mesh.positions[j] - p;
      const double dist2 = double(d.x) * d.x + double(d.y) * d.y + double(d.z) * d.z;
      if (dist2 < best) {
        best = dist2;
        nearest = j;
      }
    }
    normals[i] = normals[nearest];
  }
}

}  // namespace

std::vector<Vec3f> area_weighted_vertex_normals(const Mesh& mesh, std::size_t* isolated_vertices) {
  validate_mesh(mesh);
  // Sums in double: a vertex of a fine mesh collects many small cross products of similar size.
  std::vector<Vec3d> sums(mesh.positions.size());
  // Sum of the lengths added to each vertex: the scale of the rounding noise in its sum.
  std::vector<double> magnitudes(mesh.positions.size(), 0.0);
  for (const auto& tri : mesh.triangles) {
    const Vec3d a = to_double(mesh.positions[tri[0]]);
    const Vec3d b = to_double(mesh.positions[tri[1]]);
    const Vec3d c = to_double(mesh.positions[tri[2]]);
    const Vec3d twice_area_normal = cross(b - a, c - a);
    const double magnitude = length(twice_area_normal);
    for (std::uint32_t corner : tri) {
      sums[corner] = sums[corner] + twice_area_normal;
      magnitudes[corner] += magnitude;
    }
  }
  // Meshes such as the Stanford dragon hold double-sided patches: a triangle listed in both
  // windings. At a vertex on nothing else the face normals cancel, up to rounding; what is left
  // has no direction, so a sum far below its terms counts as zero, like a degenerate one.
  constexpr double kCancelled = 1e-9;
  std::vector<Vec3f> normals(sums.size());
  std::size_t isolated = 0;
  for (std::size_t i = 0; i < sums.size(); ++i) {
    const double sum_length = length(sums[i]);
    // NaN (non-finite positions) fails this test too.
    if (!(sum_length > kCancelled * magnitudes[i])) {
      ++isolated;
      continue;
    }
    normals[i] = to_float(Vec3d{sums[i].x / sum_length, sums[i].y / sum_length, sums[i].z / sum_length});
  }
  if (isolated_vertices) *isolated_vertices = isolated;
  return normals;
}

PointCloud mesh_vertices_to_points(const Mesh& mesh) {
  validate_mesh(mesh);
  const bool own_normals = !mesh.normals.empty();
  const bool has_colors = !mesh.colors.empty();
  PointCloud cloud;
  cloud.positions = mesh.positions;
  cloud.normals = own_normals ? mesh.normals : area_weighted_vertex_normals(mesh);
  if (!own_normals) borrow_nearest_normals(mesh, cloud.normals);
  if (has_colors) cloud.colors = mesh.colors;
  return cloud;
}

}  // namespace pointvis
