// Reading and writing by file extension (include/pointvis/io.h).
//
// A mesh file read as a cloud: when its vertices carry normals they are the cloud as they are
// (every vertex, every extra property, in file order); when they do not, the cloud is
// mesh_vertices_to_points of the mesh (vertices on no triangle of positive area dropped,
// area-weighted normals), with the PLY's extra properties kept for the surviving vertices.
#include <algorithm>
#include <cctype>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/sample.h"

namespace pointvis {
namespace {

enum class FileKind { ply, obj, xyz_text, unknown };

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

FileKind kind_of(const std::string& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".ply") return FileKind::ply;
  if (ext == ".obj") return FileKind::obj;
  if (ext == ".xyz" || ext == ".txt" || ext == ".pts" || ext == ".csv") return FileKind::xyz_text;
  return FileKind::unknown;
}

[[noreturn]] void unsupported_read(const std::string& path, const std::string& supported) {
  const std::string ext = lower_extension(path);
  ErrorLocation where;
  where.file = path;
  throw_bad_input(where, (ext.empty() ? std::string("no file extension") : "unsupported extension '" + ext + "'") +
                             "; expected " + supported);
}

Mesh mesh_of(PlyData&& ply) {
  Mesh mesh;
  mesh.positions = std::move(ply.points.positions);
  mesh.normals = std::move(ply.points.normals);
  mesh.colors = std::move(ply.points.colors);
  mesh.triangles = std::move(ply.triangles);
  return mesh;
}

// mesh_vertices_to_points for a PLY without vertex normals, keeping its extra properties: the same
// vertices survive (used by a triangle, non-zero area-weighted normal), in the same order.
PointCloud ply_mesh_vertices_as_points(PlyData&& ply) {
  std::vector<ScalarAttribute> extra;
  for (ScalarAttribute& attribute : ply.points.extra)
    if (attribute.values.size() == ply.points.positions.size()) extra.push_back(std::move(attribute));
  const Mesh mesh = mesh_of(std::move(ply));
  const std::vector<Vec3f> normals = area_weighted_vertex_normals(mesh);
  std::vector<std::uint8_t> used(mesh.positions.size(), 0);
  for (const auto& tri : mesh.triangles)
    for (std::uint32_t corner : tri) used[corner] = 1;

  PointCloud cloud;
  for (const ScalarAttribute& attribute : extra) cloud.extra.push_back({attribute.name, attribute.type, {}});
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const Vec3f n = normals[i];
    if (!used[i] || (n.x == 0 && n.y == 0 && n.z == 0)) continue;
    cloud.positions.push_back(mesh.positions[i]);
    cloud.normals.push_back(n);
    if (!mesh.colors.empty()) cloud.colors.push_back(mesh.colors[i]);
    for (std::size_t k = 0; k < extra.size(); ++k) cloud.extra[k].values.push_back(extra[k].values[i]);
  }
  return cloud;
}

}  // namespace

PointCloud read_point_cloud(const std::string& path) {
  switch (kind_of(path)) {
    case FileKind::ply: {
      PlyData ply = read_ply(path);
      if (ply.triangles.empty() || ply.points.has_normals()) return std::move(ply.points);
      return ply_mesh_vertices_as_points(std::move(ply));
    }
    case FileKind::obj:
      // read_obj gives normals only when every vertex has one, so this keeps every vertex then.
      return mesh_vertices_to_points(read_obj(path));
    case FileKind::xyz_text:
      return read_xyz(path);
    case FileKind::unknown:
      break;
  }
  unsupported_read(path, ".ply, .obj, .xyz, .txt, .pts or .csv");
}

Mesh read_mesh(const std::string& path) {
  Mesh mesh;
  switch (kind_of(path)) {
    case FileKind::ply:
      mesh = mesh_of(read_ply(path));
      break;
    case FileKind::obj:
      mesh = read_obj(path);
      break;
    case FileKind::xyz_text:
    case FileKind::unknown:
      unsupported_read(path, ".ply or .obj (a mesh)");
  }
  if (mesh.triangles.empty()) {
    ErrorLocation where;
    where.file = path;
    throw_bad_input(where, "has no faces; expected a triangle mesh");
  }
  return mesh;
}

void write_point_cloud(const std::string& path, const PointCloud& cloud, const PlyWriteOptions& options) {
  const std::string ext = lower_extension(path);
  if (ext == ".ply") return write_ply(path, cloud, options);
  if (ext == ".xyz" || ext == ".txt") {
    if (!options.visible.empty())
      throw_bad_argument(path + ": XYZ text cannot hold the visible flag; write PLY to keep it");
    return write_xyz(path, cloud);
  }
  throw_bad_argument(path + ": " +
                     (ext.empty() ? std::string("no file extension") : "unsupported extension '" + ext + "'") +
                     " for writing; expected .ply, .xyz or .txt");
}

}  // namespace pointvis
