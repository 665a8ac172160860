// COLMAP text models (include/pointvis/colmap.h): cameras.txt, images.txt and points3D.txt, and
// read_colmap_model, which reads whichever form a folder holds.
//
// Lines, tokens and numbers come from the shared scanner (text_scan.h); every failure names the
// file, the line and the field that was expected. The camera models and the pose are shared with
// the binary reader (colmap_model.h).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "colmap_model.h"
#include "pointvis/colmap.h"
#include "pointvis/error.h"
#include "pointvis/io.h"
#include "text_scan.h"

namespace pointvis {
namespace {

namespace fs = std::filesystem;
using std::size_t;

/// A file and line, for the errors of one line.
struct At {
  const std::string& source;
  std::int64_t line;
  [[noreturn]] void fail(const std::string& message) const { throw_bad_input(text::at_line(source, line), message); }
};

/// Calls f(at, line, tokens, lines) for each line of `text` that is neither blank nor a '#'
/// comment, `line` trimmed and `tokens` its blank-separated fields; `lines` lets f read on.
template <class F>
void for_each_record(std::string_view text, const std::string& source, F&& f) {
  text::LineReader lines(text);
  text::Line raw;
  std::vector<std::string_view> tokens;
  while (lines.next(raw)) {
    if (raw.content.empty() || raw.content.front() == '#') continue;
    text::split_blanks(raw.content, tokens);
    f(At{source, raw.number}, raw.content, tokens, lines);
  }
}

double parse_real(const At& at, std::string_view token, const std::string& field) {
  const text::Parsed<double> v = text::parse_double(token);
  if (v.status == text::NumberStatus::out_of_range)
    at.fail(field + " = " + text::quoted(token) + " is out of range; expected a finite number");
  if (!v.ok()) at.fail(field + " = " + text::quoted(token) + " is not a number; expected a finite number");
  if (!std::isfinite(v.value)) at.fail(field + " = " + text::quoted(token) + " is NaN or infinite; expected a finite number");
  return v.value;
}

template <class Int = int>
Int parse_count(const At& at, std::string_view token, const char* field) {
  const text::Parsed<long long> v = text::parse_integer<long long>(token);
  if (!v.ok() || v.value < 0 || v.value > static_cast<long long>(std::numeric_limits<Int>::max()))
    at.fail(std::string(field) + " = " + text::quoted(token) + "; expected an integer in [0, " +
            std::to_string(std::numeric_limits<Int>::max()) + "]");
  return static_cast<Int>(v.value);
}

struct CameraEntry {
  std::string model;
  Camera intrinsics;  ///< pose left as identity
};

std::map<int, CameraEntry> parse_cameras(std::string_view text, const std::string& source) {
  std::map<int, CameraEntry> cameras;
  for_each_record(text, source, [&](const At& at, std::string_view, const std::vector<std::string_view>& tokens,
                                    text::LineReader&) {
    if (tokens.size() < 4)
      at.fail("expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS...; got " + std::to_string(tokens.size()) + " fields");
    const int id = parse_count(at, tokens[0], "CAMERA_ID");
    bool known = false;
    const colmap::ModelLayout* layout = colmap::find_model(tokens[1], known);
    if (layout == nullptr)
      at.fail("camera model " + text::quoted(tokens[1]) + (known ? " is not supported" : " is unknown") + "; expected one of " +
              colmap::supported_models() + " (colmap image_undistorter writes PINHOLE cameras for undistorted images)");
    const size_t got = tokens.size() - 4;
    if (got != layout->count)
      at.fail("camera model " + std::string(layout->name) + " has " + std::to_string(layout->count) + " parameters (" +
              layout->params + "); got " + std::to_string(got));
    const long long width = parse_count(at, tokens[2], "WIDTH"), height = parse_count(at, tokens[3], "HEIGHT");
    std::vector<double> params;
    const std::string_view names = layout->params;  // "fx, fy, cx, cy"
    size_t name_start = 0;
    for (size_t i = 4; i < tokens.size(); ++i) {
      const size_t name_end = std::min(names.find(',', name_start), names.size());
      const std::string name(names.substr(name_start, name_end - name_start));
      name_start = name_end + 2;
      params.push_back(parse_real(at, tokens[i], layout->name + std::string(" parameter ") + name));
    }
    std::string problem;
    CameraEntry entry{layout->name, colmap::intrinsics(*layout, width, height, params, problem)};
    if (!problem.empty()) at.fail(problem);
    if (!cameras.emplace(id, std::move(entry)).second)
      at.fail("CAMERA_ID " + std::to_string(id) + " appears twice; expected unique camera ids");
  });
  return cameras;
}

ColmapModel read_model_files(const fs::path& folder, const char* cameras_file, const char* images_file,
                             ColmapModel (*parse)(std::span<const std::byte>, std::span<const std::byte>,
                                                  const std::string&, const std::string&)) {
  const fs::path cameras_path = folder / cameras_file;
  const fs::path images_path = folder / images_file;
  std::error_code ec;
  if (!fs::is_regular_file(images_path, ec))
    throw_bad_input(in_file(images_path.string()),
                    "missing; expected " + std::string(images_file) + " beside " + cameras_path.string() +
                        " (one pose per image)");
  const auto cameras_bytes = read_file_bytes(cameras_path.string());
  const auto images_bytes = read_file_bytes(images_path.string());
  ColmapModel model = parse(cameras_bytes, images_bytes, cameras_path.string(), images_path.string());
  model.directory = folder.string();
  model.binary = std::string_view(cameras_file).ends_with(".bin");
  return model;
}

ColmapModel parse_text_bytes(std::span<const std::byte> cameras, std::span<const std::byte> images,
                             const std::string& cameras_source, const std::string& images_source) {
  return parse_colmap_text(text::as_text(cameras), text::as_text(images), cameras_source, images_source);
}

[[noreturn]] void no_model(const std::string& dir, const char* which) {
  throw_bad_input(in_file((fs::path(dir) / which).string()),
                  "missing; expected a COLMAP model (cameras.txt and images.txt, or cameras.bin and images.bin) in " +
                      dir + " or in its sparse/0, 0 or sparse folder");
}

void check_folder(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw_bad_input(in_file(dir), "not a folder; expected a COLMAP model folder (cameras and images, .txt or .bin)");
}

}  // namespace

std::array<double, 9> rotation_from_quaternion(double qw, double qx, double qy, double qz) {
  if (!std::isfinite(qw) || !std::isfinite(qx) || !std::isfinite(qy) || !std::isfinite(qz))
    throw_bad_argument("quaternion has a NaN or infinite component");
  // Scaled by the largest component first, so that the squares neither under- nor overflow.
  const double largest = std::max({std::abs(qw), std::abs(qx), std::abs(qy), std::abs(qz)});
  if (!(largest > 0)) throw_bad_argument("quaternion is zero; expected a rotation (a non-zero quaternion)");
  const double sw = qw / largest, sx = qx / largest, sy = qy / largest, sz = qz / largest;
  const double norm = std::sqrt(sw * sw + sx * sx + sy * sy + sz * sz);
  const double w = sw / norm, x = sx / norm, y = sy / norm, z = sz / norm;
  return {1 - 2 * (y * y + z * z), 2 * (x * y - z * w),     2 * (x * z + y * w),
          2 * (x * y + z * w),     1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
          2 * (x * z - y * w),     2 * (y * z + x * w),     1 - 2 * (x * x + y * y)};
}

ColmapModel parse_colmap_text(std::string_view cameras_txt, std::string_view images_txt,
                              const std::string& cameras_source, const std::string& images_source) {
  const std::map<int, CameraEntry> cameras = parse_cameras(cameras_txt, cameras_source);
  ColmapModel model;
  std::set<int> image_ids;
  std::vector<std::string_view> points_tokens;
  for_each_record(images_txt, images_source, [&](const At& at, std::string_view line,
                                                 const std::vector<std::string_view>& tokens, text::LineReader& lines) {
    if (tokens.size() < 10)
      at.fail("expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME (10 fields); got " + std::to_string(tokens.size()));
    ColmapImage image;
    image.image_id = parse_count(at, tokens[0], "IMAGE_ID");
    static constexpr const char* kPoseFields[7] = {"QW", "QX", "QY", "QZ", "TX", "TY", "TZ"};
    double pose[7];
    for (size_t k = 0; k < 7; ++k) pose[k] = parse_real(at, tokens[1 + k], kPoseFields[k]);
    image.camera_id = parse_count(at, tokens[8], "CAMERA_ID");
    // NAME is the rest of the line: names with blanks are kept whole.
    image.name = std::string(text::trim(line.substr(static_cast<size_t>(tokens[9].data() - line.data()))));
    if (!image_ids.insert(image.image_id).second)
      at.fail("IMAGE_ID " + std::to_string(image.image_id) + " appears twice; expected unique image ids");
    const auto found = cameras.find(image.camera_id);
    if (found == cameras.end())
      at.fail("CAMERA_ID " + std::to_string(image.camera_id) + " is not in " + cameras_source +
              "; expected the id of a camera listed there");
    std::string problem;
    image.model = found->second.model;
    image.camera = found->second.intrinsics;
    image.camera.world_to_camera = colmap::pose({pose[0], pose[1], pose[2], pose[3]}, {pose[4], pose[5], pose[6]}, problem);
    if (!problem.empty()) at.fail(problem);
    try {
      validate_camera(image.camera);
    } catch (const Error& e) {
      at.fail("image " + text::quoted(image.name) + ": " + e.message());
    }

    // The points line follows unconditionally, as COLMAP reads it (it may be empty). It holds
    // X Y POINT3D_ID triples; anything else usually means the points lines were dropped and
    // the next image line would be taken for one.
    text::Line points;
    if (lines.next(points)) {
      text::split_blanks(points.text, points_tokens);
      if (points_tokens.size() % 3 != 0)
        At{images_source, points.number}.fail("expected the 2D points line of image " + std::to_string(image.image_id) +
                                              " (X Y POINT3D_ID triples, possibly empty); got " +
                                              std::to_string(points_tokens.size()) + " fields");
    }
    model.images.push_back(std::move(image));
  });
  if (model.images.empty())
    throw_bad_input(in_file(images_source), "lists no images; expected at least one registered image (a COLMAP "
                                            "reconstruction that registered none has no cameras to use)");
  return model;
}

ColmapModel read_colmap_text(const std::string& dir) {
  check_folder(dir);
  const fs::path folder = colmap::model_folder(dir, "cameras.txt");
  if (folder.empty()) {
    const fs::path binary = colmap::model_folder(dir, "cameras.bin");
    if (!binary.empty())
      throw_bad_input(in_file(binary.string()),
                      "holds a binary COLMAP model (cameras.bin, images.bin), which read_colmap_text does not read: "
                      "read_colmap_model reads both forms (or convert it with `colmap model_converter --input_path " +
                          binary.string() + " --output_path " + binary.string() + " --output_type TXT`)");
    no_model(dir, "cameras.txt");
  }
  return read_model_files(folder, "cameras.txt", "images.txt", parse_text_bytes);
}

ColmapModel read_colmap_binary(const std::string& dir) {
  check_folder(dir);
  const fs::path folder = colmap::model_folder(dir, "cameras.bin");
  if (folder.empty()) no_model(dir, "cameras.bin");
  return read_model_files(folder, "cameras.bin", "images.bin", parse_colmap_binary);
}

ColmapModel read_colmap_model(const std::string& dir) {
  check_folder(dir);
  // The text model where there is one (a converted model is usually the one meant), else binary.
  for (const fs::path& place : {fs::path(dir), fs::path(dir) / "sparse" / "0", fs::path(dir) / "0", fs::path(dir) / "sparse"}) {
    std::error_code ec;
    if (fs::is_regular_file(place / "cameras.txt", ec)) return read_model_files(place, "cameras.txt", "images.txt", parse_text_bytes);
    if (fs::is_regular_file(place / "cameras.bin", ec)) return read_model_files(place, "cameras.bin", "images.bin", parse_colmap_binary);
  }
  no_model(dir, "cameras.txt");
}

PointCloud parse_colmap_points_text(std::string_view points_txt, const std::string& source) {
  PointCloud cloud;
  ScalarAttribute id{"point3d_id", ScalarType::float64, {}}, error{"error", ScalarType::float64, {}},
      track{"track_length", ScalarType::uint32, {}};
  std::vector<Vec3d> world;
  for_each_record(points_txt, source, [&](const At& at, std::string_view, const std::vector<std::string_view>& tokens,
                                          text::LineReader&) {
    if (tokens.size() < 8 || (tokens.size() - 8) % 2 != 0)
      at.fail("expected POINT3D_ID X Y Z R G B ERROR and (IMAGE_ID, POINT2D_IDX) pairs; got " +
              std::to_string(tokens.size()) + " fields");
    id.values.push_back(static_cast<double>(parse_count<long long>(at, tokens[0], "POINT3D_ID")));
    world.push_back({parse_real(at, tokens[1], "X"), parse_real(at, tokens[2], "Y"), parse_real(at, tokens[3], "Z")});
    std::uint8_t rgb[3];
    for (size_t k = 0; k < 3; ++k) {
      const int v = parse_count(at, tokens[4 + k], k == 0 ? "R" : k == 1 ? "G" : "B");
      if (v > 255) at.fail("colour " + text::quoted(tokens[4 + k]) + "; expected an integer 0..255");
      rgb[k] = static_cast<std::uint8_t>(v);
    }
    cloud.colors.push_back({rgb[0], rgb[1], rgb[2]});
    error.values.push_back(parse_real(at, tokens[7], "ERROR"));
    track.values.push_back(static_cast<double>((tokens.size() - 8) / 2));
  });
  cloud.origin = choose_origin(world);
  cloud.positions = positions_relative_to(world, cloud.origin, source);
  cloud.extra = {std::move(id), std::move(error), std::move(track)};
  return cloud;
}

PointCloud read_colmap_points(const std::string& dir) {
  check_folder(dir);
  for (const fs::path& place : {fs::path(dir), fs::path(dir) / "sparse" / "0", fs::path(dir) / "0", fs::path(dir) / "sparse"}) {
    std::error_code ec;
    if (fs::is_regular_file(place / "points3D.txt", ec)) {
      const auto bytes = read_file_bytes((place / "points3D.txt").string());
      return parse_colmap_points_text(text::as_text(bytes), (place / "points3D.txt").string());
    }
    if (fs::is_regular_file(place / "points3D.bin", ec)) {
      const auto bytes = read_file_bytes((place / "points3D.bin").string());
      return parse_colmap_points_binary(bytes, (place / "points3D.bin").string());
    }
  }
  throw_bad_input(in_file((fs::path(dir) / "points3D.txt").string()),
                  "missing; expected points3D.txt or points3D.bin in " + dir + " or in its sparse/0, 0 or sparse folder");
}

}  // namespace pointvis
