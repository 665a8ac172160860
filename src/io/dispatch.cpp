// Reading and writing by file extension (include/pointvis/io.h).
//
// A mesh file read as a cloud is every vertex, with every extra property, in file order: with its
// own normals when the file has them, else mesh_vertices_to_points' area-weighted normals.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/sample.h"
#include "pointvis/scan_io.h"

namespace pointvis {
namespace {

enum class FileKind { ply, obj, xyz_text, las, pcd, pts, column_text, unknown };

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
  if (ext == ".xyz") return FileKind::xyz_text;
  if (ext == ".txt" || ext == ".csv") return FileKind::column_text;
  if (ext == ".pts") return FileKind::pts;
  if (ext == ".las" || ext == ".laz") return FileKind::las;  // read_las explains that LAZ is not supported
  if (ext == ".pcd") return FileKind::pcd;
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

// A cloud keeps unusable points in their slots (PointCloud), but a triangle cannot be drawn, sampled
// or given a normal through a vertex at NaN: a mesh's vertices must all be finite.
void check_mesh_vertices(std::span<const Vec3f> positions, const std::string& path) {
  for (std::size_t i = 0; i < positions.size(); ++i)
    if (!is_usable_position(positions[i])) {
      ErrorLocation where = in_file(path);
      where.element = static_cast<std::int64_t>(i);
      where.element_name = "vertex";
      throw_bad_input(where, "position is NaN or infinite; expected finite coordinates for a mesh's vertices");
    }
}

// mesh_vertices_to_points for a PLY without vertex normals, keeping its extra properties (it keeps
// every vertex in order, so they still line up).
PointCloud ply_mesh_vertices_as_points(PlyData&& ply) {
  std::vector<ScalarAttribute> extra = std::move(ply.points.extra);
  PointCloud cloud = mesh_vertices_to_points(mesh_of(std::move(ply)));
  cloud.extra = std::move(extra);
  return cloud;
}

}  // namespace

PointCloud read_point_cloud(const std::string& path) {
  switch (kind_of(path)) {
    case FileKind::ply: {
      PlyData ply = read_ply(path);
      if (ply.triangles.empty()) return std::move(ply.points);
      check_mesh_vertices(ply.points.positions, path);
      if (ply.points.has_normals()) return std::move(ply.points);
      return ply_mesh_vertices_as_points(std::move(ply));
    }
    case FileKind::obj:
      // read_obj gives normals only when every vertex has one, so this keeps every vertex then.
      return mesh_vertices_to_points(read_obj(path));
    case FileKind::xyz_text:
      return read_xyz(path);
    case FileKind::las:
      // Positions relative to the origin (PointCloud::origin).
      return std::move(read_las(path).points);
    case FileKind::pcd:
      return std::move(read_pcd(path).points);
    case FileKind::pts:
      return read_pts(path);
    case FileKind::column_text:
      return read_text_columns(path);
    case FileKind::unknown:
      break;
  }
  unsupported_read(path, ".ply, .obj, .xyz, .txt, .csv, .pts, .las or .pcd");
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
    case FileKind::las:
    case FileKind::pcd:
    case FileKind::pts:
    case FileKind::column_text:
    case FileKind::unknown:
      unsupported_read(path, ".ply or .obj (a mesh)");
  }
  if (mesh.triangles.empty()) throw_bad_input(in_file(path), "has no faces; expected a triangle mesh");
  check_mesh_vertices(mesh.positions, path);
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
  if (ext == ".las" || ext == ".pcd") {
    if (!options.visible.empty())
      throw_bad_argument(path + ": this writer does not take the visible flag; write PLY to keep it");
    if (ext == ".pcd") return write_pcd(path, cloud, PcdEncoding::binary);
    // The stored integers resolve what a float resolves at the cloud's largest local coordinate
    // (its positions are floats relative to its origin), in a decimal step as LAS tools expect, so
    // read_las and read_point_cloud give back the same world coordinates (LasData::origin); the
    // offset is the box's world corner, so the integers fit an int32.
    LasWriteOptions las;
    const Bounds b = bounding_box(cloud.positions);
    if (b.min.x <= b.max.x) {
      const double largest = std::max({std::abs(double(b.min.x)), std::abs(double(b.min.y)), std::abs(double(b.min.z)),
                                       std::abs(double(b.max.x)), std::abs(double(b.max.y)), std::abs(double(b.max.z))});
      const double step =
          largest > 0 ? std::max(std::pow(10.0, std::ceil(std::log10(2 * largest / 16777216.0))), 1e-9) : 1e-6;
      las.scale = {step, step, step};
      las.offset = cloud.origin + to_double(b.min);
    }
    return write_las(path, cloud, las);
  }
  throw_bad_argument(path + ": " +
                     (ext.empty() ? std::string("no file extension") : "unsupported extension '" + ext + "'") +
                     " for writing; expected .ply, .xyz, .txt, .las or .pcd");
}

}  // namespace pointvis
