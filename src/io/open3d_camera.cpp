// Open3D's PinholeCameraParameters and PinholeCameraTrajectory JSON (include/pointvis/camera_io.h),
// as o3d.io.write_pinhole_camera_parameters / write_pinhole_camera_trajectory write them: matrices
// stored column by column (Eigen's order), extrinsic world-to-camera with OpenCV axes.
#include <array>
#include <string>
#include <vector>

#include "camera_formats.h"
#include "json_fields.h"
#include "pointvis/camera_io.h"
#include "pointvis/error.h"
#include "text_scan.h"

namespace pointvis {
namespace {

using json_fields::fail;
using json_fields::json;
using json_fields::Where;

Camera open3d_parameters(const json& p, const Where& where, CameraSet& set) {
  if (!p.is_object() || !p.contains("intrinsic") || !p.contains("extrinsic"))
    fail(where, "expected a PinholeCameraParameters object with \"intrinsic\" and \"extrinsic\"");
  const json& intrinsic = p.at("intrinsic");
  if (!intrinsic.is_object()) fail(where, "key \"intrinsic\" is " + json_fields::describe(intrinsic) + "; expected an object");
  Camera c;
  c.width = static_cast<int>(json_fields::whole_number(intrinsic, "width", 1, kMaxImageSide, where));
  c.height = static_cast<int>(json_fields::whole_number(intrinsic, "height", 1, kMaxImageSide, where));
  const std::vector<double> k = json_fields::matrix(intrinsic, "intrinsic_matrix", 3, 3, where, true);
  if (k[1] != 0 || k[3] != 0 || k[6] != 0 || k[7] != 0 || k[8] != 1)
    fail(where, "key \"intrinsic_matrix\" is not [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (column by column: fx 0 0 0 fy 0 "
                "cx cy 1)");
  // Open3D's pixel centres are at integer coordinates (cx = 319.5 for 640 pixels); ours at +0.5.
  c.fx = k[0];
  c.fy = k[4];
  c.cx = k[2] + 0.5;
  c.cy = k[5] + 0.5;
  const std::vector<double> e = json_fields::matrix(p, "extrinsic", 4, 4, where, true);
  if (!(e[12] == 0 && e[13] == 0 && e[14] == 0 && e[15] == 1))
    fail(where, "key \"extrinsic\" last row is [" + text::number_text(e[12]) + " " + text::number_text(e[13]) + " " +
                    text::number_text(e[14]) + " " + text::number_text(e[15]) + "]; expected [0 0 0 1]");
  std::copy(e.begin(), e.end(), c.world_to_camera.begin());
  camera_formats::repair_rotation(c.world_to_camera, "extrinsic", where, set);
  try {
    validate_camera(c);
  } catch (const Error& error) {
    fail(where, error.message());
  }
  return c;
}

}  // namespace

CameraSet camera_formats::open3d_camera(const json& file, const std::string& path) {
  CameraSet set;
  set.format = CameraFileFormat::open3d_pinhole;
  const Where top{path};
  const std::string class_name = file.is_object() && file.contains("class_name") && file.at("class_name").is_string()
                                     ? file.at("class_name").get<std::string>()
                                     : std::string();
  if (class_name == "PinholeCameraParameters") {
    set.cameras.push_back({"0", open3d_parameters(file, top, set)});
  } else if (class_name == "PinholeCameraTrajectory") {
    if (!file.contains("parameters") || !file.at("parameters").is_array() || file.at("parameters").empty())
      fail(top, "a PinholeCameraTrajectory needs a non-empty \"parameters\" list");
    const json& list = file.at("parameters");
    for (std::size_t k = 0; k < list.size(); ++k)
      set.cameras.push_back(
          {std::to_string(k), open3d_parameters(list[k], Where{path, static_cast<std::int64_t>(k), "camera"}, set)});
  } else {
    fail(top, "\"class_name\" is " + (class_name.empty() ? std::string("missing or not a string") : text::quoted(class_name)) +
                  "; expected \"PinholeCameraParameters\" or \"PinholeCameraTrajectory\" (Open3D)");
  }
  return set;
}

CameraSet read_open3d_camera(const std::string& path) {
  return camera_formats::open3d_camera(json_fields::parse_file(path), path);
}

}  // namespace pointvis
