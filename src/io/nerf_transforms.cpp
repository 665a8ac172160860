// NeRF / instant-ngp / nerfstudio "transforms.json" (include/pointvis/camera_io.h).
//
// Written from the format as the NeRF synthetic data, instant-ngp's colmap2nerf.py and nerfstudio
// write it: frames of {"file_path", "transform_matrix"} with shared or per-frame intrinsics. The
// matrix is camera-to-world with OpenGL camera axes (x right, y up, looking along -z); cx, cy are
// in the top-left-corner convention (colmap2nerf copies COLMAP's), as ours. instant-ngp's "scale"
// and "offset", which it applies to the scene when it loads it, are not applied: the cameras are
// those of the file's own frame.
#include <stb_image.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include "camera_formats.h"
#include "json_fields.h"
#include "pointvis/camera_io.h"
#include "pointvis/error.h"
#include "text_scan.h"

namespace pointvis {
namespace {

namespace fs = std::filesystem;
using json_fields::fail;
using json_fields::json;
using json_fields::Where;

/// `key` of the frame, else of the file, else nothing.
const json* lookup(const json& frame, const json& file, const char* key) {
  if (frame.contains(key)) return &frame.at(key);
  if (file.contains(key)) return &file.at(key);
  return nullptr;
}

std::optional<double> number_of(const json& frame, const json& file, const char* key, const Where& where) {
  if (frame.contains(key)) return json_fields::number(frame, key, where);
  if (file.contains(key)) return json_fields::number(file, key, Where(where.source));
  return std::nullopt;
}

/// The frame's image: file_path relative to the file's folder, also tried with the extensions the
/// NeRF synthetic data leaves out.
std::optional<fs::path> image_of(const fs::path& folder, const std::string& file_path) {
  std::error_code ec;
  const fs::path base = folder / file_path;
  if (fs::is_regular_file(base, ec)) return base;
  for (const char* ext : {".png", ".jpg", ".jpeg", ".PNG", ".JPG"}) {
    fs::path with = base;
    with += ext;
    if (fs::is_regular_file(with, ec)) return with;
  }
  return std::nullopt;
}

}  // namespace

CameraSet camera_formats::nerf_transforms(const json& file, const std::string& path, bool skip_frames_without_image) {
  CameraSet set;
  set.format = CameraFileFormat::nerf_transforms;
  const Where top{path};
  if (!file.is_object() || !file.contains("frames") || !file.at("frames").is_array())
    fail(top, "expected a NeRF transforms file: an object with a \"frames\" list");
  const json& frames = file.at("frames");
  const fs::path folder = fs::path(path).parent_path();
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const json& frame = frames[k];
    const Where where{path, static_cast<std::int64_t>(k), "frame"};
    if (!frame.is_object()) fail(where, "expected a frame object {\"file_path\": ..., \"transform_matrix\": ...}, got " +
                                            json_fields::describe(frame));
    const std::string file_path = json_fields::string(frame, "file_path", where);
    const std::optional<fs::path> image = image_of(folder, file_path);
    if (!image && skip_frames_without_image) {
      set.notes.push_back(path + ": frame " + std::to_string(k) + " skipped: its image " + text::quoted(file_path) +
                          " is not in " + (folder.empty() ? std::string(".") : folder.string()));
      continue;
    }
    if (const json* model = lookup(frame, file, "camera_model")) {
      const std::string name = model->is_string() ? model->get<std::string>() : std::string();
      if (name != "OPENCV" && name != "PINHOLE")
        fail(where, "camera_model " + (model->is_string() ? text::quoted(name) : json_fields::describe(*model)) +
                        " is not supported; expected \"OPENCV\" or \"PINHOLE\" (fisheye models are not read)");
    }

    // Image size: "w", "h", else the image file's own.
    Camera c;
    const std::optional<double> w = number_of(frame, file, "w", where), h = number_of(frame, file, "h", where);
    if (w && h) {
      if (!(*w >= 1 && *w <= kMaxImageSide && *h >= 1 && *h <= kMaxImageSide && std::floor(*w) == *w &&
            std::floor(*h) == *h))
        fail(where, "image size w = " + text::number_text(*w) + ", h = " + text::number_text(*h) +
                        "; expected whole numbers of pixels in [1, " + std::to_string(kMaxImageSide) + "]");
      c.width = static_cast<int>(*w);
      c.height = static_cast<int>(*h);
    } else {
      int iw = 0, ih = 0, channels = 0;
      if (!image || stbi_info(image->string().c_str(), &iw, &ih, &channels) == 0)
        fail(where, "no \"w\" and \"h\" and no readable image " + text::quoted(file_path) +
                        " to take the size from; expected the image size in pixels");
      c.width = iw;
      c.height = ih;
    }

    // Focal lengths: fl_x / fl_y, else from the field of view.
    std::optional<double> fx = number_of(frame, file, "fl_x", where), fy = number_of(frame, file, "fl_y", where);
    const auto from_angle = [](double size, double angle) { return 0.5 * size / std::tan(0.5 * angle); };
    if (!fx)
      if (const std::optional<double> ax = number_of(frame, file, "camera_angle_x", where)) {
        if (!(*ax > 0 && *ax < std::numbers::pi)) fail(where, "camera_angle_x = " + text::number_text(*ax) + "; expected radians in (0, pi)");
        fx = from_angle(c.width, *ax);
      }
    if (!fy)
      if (const std::optional<double> ay = number_of(frame, file, "camera_angle_y", where)) {
        if (!(*ay > 0 && *ay < std::numbers::pi)) fail(where, "camera_angle_y = " + text::number_text(*ay) + "; expected radians in (0, pi)");
        fy = from_angle(c.height, *ay);
      }
    if (!fx) fail(where, "no focal length: expected \"fl_x\" or \"camera_angle_x\" (in the frame or at the top)");
    c.fx = *fx;
    c.fy = fy.value_or(*fx);
    c.cx = number_of(frame, file, "cx", where).value_or(0.5 * c.width);
    c.cy = number_of(frame, file, "cy", where).value_or(0.5 * c.height);
    c.distortion.k1 = number_of(frame, file, "k1", where).value_or(0);
    c.distortion.k2 = number_of(frame, file, "k2", where).value_or(0);
    c.distortion.k3 = number_of(frame, file, "k3", where).value_or(0);
    c.distortion.p1 = number_of(frame, file, "p1", where).value_or(0);
    c.distortion.p2 = number_of(frame, file, "p2", where).value_or(0);

    const std::vector<double> m = json_fields::matrix(frame, "transform_matrix", 4, 4, where);
    if (!(m[12] == 0 && m[13] == 0 && m[14] == 0 && m[15] == 1))
      fail(where, "key \"transform_matrix\" last row is [" + text::number_text(m[12]) + " " + text::number_text(m[13]) +
                      " " + text::number_text(m[14]) + " " + text::number_text(m[15]) + "]; expected [0 0 0 1]");
    std::array<double, 16> c2w{};
    std::copy(m.begin(), m.end(), c2w.begin());
    repair_rotation(c2w, "transform_matrix", where, set);
    c.world_to_camera = world_to_camera_from_camera_to_world(c2w, AxisConvention::opengl);
    try {
      validate_camera(c);
    } catch (const Error& e) {
      fail(where, e.message());
    }
    set.cameras.push_back({file_path, c});
  }
  if (set.cameras.empty())
    fail(top, frames.empty() ? "\"frames\" is empty; expected at least one frame"
                             : "none of the " + std::to_string(frames.size()) + " frames has its image in " +
                                   (folder.empty() ? std::string(".") : folder.string()) +
                                   "; expected the images beside the file (as file_path names them)");
  return set;
}

CameraSet read_nerf_transforms(const std::string& path, bool skip_frames_without_image) {
  return camera_formats::nerf_transforms(json_fields::parse_file(path), path, skip_frames_without_image);
}

}  // namespace pointvis
