// read_cameras (include/pointvis/camera_io.h): which camera file a path is, and its reader.
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <string>
#include <system_error>

#include "camera_formats.h"
#include "json_fields.h"
#include "pointvis/camera_io.h"
#include "pointvis/colmap.h"
#include "pointvis/error.h"

namespace pointvis {
namespace {

namespace fs = std::filesystem;

CameraSet from_colmap(const std::string& dir) {
  ColmapModel model = read_colmap_model(dir);
  CameraSet set;
  set.format = model.binary ? CameraFileFormat::colmap_binary : CameraFileFormat::colmap_text;
  for (ColmapImage& image : model.images) set.cameras.push_back({std::move(image.name), std::move(image.camera)});
  return set;
}

std::string lowercase(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

}  // namespace

CameraSet read_cameras(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return from_colmap(path);
  const fs::path p(path);
  const std::string file = p.filename().string();
  for (const char* colmap_file : {"cameras.txt", "images.txt", "points3D.txt", "cameras.bin", "images.bin", "points3D.bin"})
    if (file == colmap_file) return from_colmap(p.parent_path().empty() ? std::string(".") : p.parent_path().string());
  if (lowercase(p.extension().string()) != ".json")
    throw_bad_input(in_file(path), "is not a camera file read here; expected a COLMAP model folder (or one of its "
                                   "cameras/images files, .txt or .bin), or a .json file: camera JSON, NeRF "
                                   "transforms.json or Open3D PinholeCameraParameters / PinholeCameraTrajectory");
  const json_fields::json value = json_fields::parse_file(path);
  if (value.is_object() && value.contains("frames")) return camera_formats::nerf_transforms(value, path, true);
  if (value.is_object() && value.contains("class_name")) return camera_formats::open3d_camera(value, path);
  return camera_formats::camera_json(value, path);
}

}  // namespace pointvis
