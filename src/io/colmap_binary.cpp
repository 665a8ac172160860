// COLMAP binary models (include/pointvis/colmap.h): cameras.bin, images.bin and points3D.bin, as
// COLMAP writes them by default (little-endian; layouts from COLMAP's src/colmap/scene/
// reconstruction_io.cc). Written from the format description; the test fixtures were made by
// COLMAP's own model_converter.
//
// Every read is checked against the bytes left; a count is checked against the bytes it needs
// before anything of its size is allocated, so a 20-byte file claiming 10^18 images fails at once.
// Errors name the file, the element ("camera 2", "image 5": its index in the file) and the byte.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "binary_types.h"
#include "colmap_model.h"
#include "pointvis/colmap.h"
#include "pointvis/error.h"
#include "text_scan.h"

namespace pointvis {
namespace {

using std::size_t;

/// A checked little-endian cursor over one file.
class Cursor {
 public:
  Cursor(std::span<const std::byte> bytes, const std::string& source) : bytes_(bytes), source_(source) {}

  /// Sets what the following reads belong to, for messages.
  void in(const char* element_name, std::uint64_t index) {
    element_name_ = element_name;
    element_ = index;
  }
  [[noreturn]] void fail(const std::string& message, size_t at) const {
    ErrorLocation where = in_file(source_);
    where.byte_offset = static_cast<std::int64_t>(at);
    if (element_name_ != nullptr) {
      where.element_name = element_name_;
      where.element = static_cast<std::int64_t>(element_);
    }
    throw_bad_input(where, message);
  }
  [[noreturn]] void fail(const std::string& message) const { fail(message, pos_); }

  template <class T>
  T read(const char* field) {
    if (sizeof(T) > bytes_.size() - pos_)
      fail(std::string("truncated: ") + field + " needs " + std::to_string(sizeof(T)) + " bytes but the file ends at byte " +
           std::to_string(bytes_.size()));
    const T v = binary::load_le<T>(bytes_.data() + pos_);
    pos_ += sizeof(T);
    return v;
  }
  /// A count of records of at least `min_bytes` each: no more than the bytes left can hold.
  std::uint64_t count(const char* field, size_t min_bytes) {
    const size_t at = pos_;
    const std::uint64_t n = read<std::uint64_t>(field);
    if (n > remaining() / min_bytes)
      fail(std::string(field) + " = " + std::to_string(n) + " records of at least " + std::to_string(min_bytes) +
               " bytes, but only " + std::to_string(remaining()) + " bytes follow; expected a count the file can hold",
           at);
    return n;
  }
  std::string read_name() {
    const void* nul = std::memchr(bytes_.data() + pos_, 0, bytes_.size() - pos_);
    if (nul == nullptr) fail("truncated: the image name has no terminating NUL byte before the end of the file");
    const size_t end = static_cast<size_t>(static_cast<const std::byte*>(nul) - bytes_.data());
    std::string name(reinterpret_cast<const char*>(bytes_.data() + pos_), end - pos_);
    pos_ = end + 1;
    return name;
  }
  void skip(std::uint64_t n, const char* what) {
    if (n > remaining()) fail(std::string("truncated: ") + what + " runs past the end of the file");
    pos_ += static_cast<size_t>(n);
  }
  size_t position() const { return pos_; }
  size_t remaining() const { return bytes_.size() - pos_; }
  void expect_end() const {
    if (pos_ != bytes_.size())
      fail(std::to_string(bytes_.size() - pos_) + " bytes after the last record; expected the file to end there");
  }

 private:
  std::span<const std::byte> bytes_;
  const std::string& source_;
  size_t pos_ = 0;
  const char* element_name_ = nullptr;
  std::uint64_t element_ = 0;
};

struct CameraEntry {
  std::string model;
  Camera intrinsics;
};

constexpr size_t kCameraMinBytes = 4 + 4 + 8 + 8;                // id, model, width, height
constexpr size_t kImageMinBytes = 4 + 7 * 8 + 4 + 1 + 8;         // id, pose, camera id, NUL, points
constexpr size_t kPoint2DBytes = 8 + 8 + 8;                      // x, y, point3D id
constexpr size_t kPoint3DMinBytes = 8 + 3 * 8 + 3 + 8 + 8;       // id, xyz, rgb, error, track length
constexpr size_t kTrackElementBytes = 4 + 4;                     // image id, point2D index

std::map<int, CameraEntry> parse_cameras(std::span<const std::byte> bytes, const std::string& source) {
  Cursor in(bytes, source);
  std::map<int, CameraEntry> cameras;
  const std::uint64_t n = in.count("the camera count", kCameraMinBytes);
  for (std::uint64_t k = 0; k < n; ++k) {
    in.in("camera", k);
    const size_t start = in.position();
    const std::uint32_t id = in.read<std::uint32_t>("CAMERA_ID");
    const std::int32_t model_id = in.read<std::int32_t>("the model id");
    const std::uint64_t width = in.read<std::uint64_t>("WIDTH"), height = in.read<std::uint64_t>("HEIGHT");
    bool known = false;
    const colmap::ModelLayout* layout = colmap::find_model(model_id, known);
    if (layout == nullptr)
      in.fail("camera model id " + std::to_string(model_id) + (known ? " is not supported" : " is unknown") +
                  "; expected one of " + colmap::supported_models() +
                  " (colmap image_undistorter writes PINHOLE cameras for undistorted images)",
              start + 4);
    std::vector<double> params(layout->count);
    for (double& p : params) p = in.read<double>("a camera parameter");
    if (id > static_cast<std::uint32_t>(std::numeric_limits<int>::max()))
      in.fail("CAMERA_ID " + std::to_string(id) + " is out of range; expected at most 2^31 - 1", start);
    std::string problem;
    CameraEntry entry{layout->name,
                      colmap::intrinsics(*layout, static_cast<long long>(std::min<std::uint64_t>(width, 1ull << 62)),
                                         static_cast<long long>(std::min<std::uint64_t>(height, 1ull << 62)), params,
                                         problem)};
    if (!problem.empty()) in.fail(problem, start);
    if (!cameras.emplace(static_cast<int>(id), std::move(entry)).second)
      in.fail("CAMERA_ID " + std::to_string(id) + " appears twice; expected unique camera ids", start);
  }
  in.in("camera", n);
  in.expect_end();
  return cameras;
}

}  // namespace

ColmapModel parse_colmap_binary(std::span<const std::byte> cameras_bin, std::span<const std::byte> images_bin,
                                const std::string& cameras_source, const std::string& images_source) {
  const std::map<int, CameraEntry> cameras = parse_cameras(cameras_bin, cameras_source);
  ColmapModel model;
  Cursor in(images_bin, images_source);
  const std::uint64_t n = in.count("the image count", kImageMinBytes);
  std::set<std::uint32_t> ids;
  for (std::uint64_t k = 0; k < n; ++k) {
    in.in("image", k);
    const size_t start = in.position();
    const std::uint32_t id = in.read<std::uint32_t>("IMAGE_ID");
    std::array<double, 4> q;
    std::array<double, 3> t;
    for (double& v : q) v = in.read<double>("the quaternion");
    for (double& v : t) v = in.read<double>("the translation");
    const std::uint32_t camera_id = in.read<std::uint32_t>("CAMERA_ID");
    ColmapImage image;
    image.name = in.read_name();
    const std::uint64_t points = in.count("the 2D point count", kPoint2DBytes);
    in.skip(points * kPoint2DBytes, "the 2D points");
    if (id > static_cast<std::uint32_t>(std::numeric_limits<int>::max()))
      in.fail("IMAGE_ID " + std::to_string(id) + " is out of range; expected at most 2^31 - 1", start);
    if (!ids.insert(id).second) in.fail("IMAGE_ID " + std::to_string(id) + " appears twice; expected unique image ids", start);
    if (image.name.empty()) in.fail("the image name is empty; expected a file name", start + 64);
    image.image_id = static_cast<int>(id);
    const auto found = camera_id <= static_cast<std::uint32_t>(std::numeric_limits<int>::max())
                           ? cameras.find(static_cast<int>(camera_id))
                           : cameras.end();
    if (found == cameras.end())
      in.fail("CAMERA_ID " + std::to_string(camera_id) + " is not in " + cameras_source +
                  "; expected the id of a camera listed there",
              start + 60);
    image.camera_id = found->first;
    image.model = found->second.model;
    image.camera = found->second.intrinsics;
    std::string problem;
    image.camera.world_to_camera = colmap::pose(q, t, problem);
    if (!problem.empty()) in.fail(problem, start + 4);
    try {
      validate_camera(image.camera);
    } catch (const Error& e) {
      in.fail("image " + text::quoted(image.name) + ": " + e.message(), start);
    }
    model.images.push_back(std::move(image));
  }
  in.in("image", n);
  in.expect_end();
  if (model.images.empty())
    throw_bad_input(in_file(images_source), "lists no images; expected at least one registered image (a COLMAP "
                                            "reconstruction that registered none has no cameras to use)");
  return model;
}

PointCloud parse_colmap_points_binary(std::span<const std::byte> points_bin, const std::string& source) {
  Cursor in(points_bin, source);
  const std::uint64_t n = in.count("the point count", kPoint3DMinBytes);
  PointCloud cloud;
  std::vector<Vec3d> world(static_cast<size_t>(n));
  cloud.colors.resize(static_cast<size_t>(n));
  ScalarAttribute id{"point3d_id", ScalarType::float64, std::vector<double>(static_cast<size_t>(n))};
  ScalarAttribute error{"error", ScalarType::float64, std::vector<double>(static_cast<size_t>(n))};
  ScalarAttribute track{"track_length", ScalarType::uint32, std::vector<double>(static_cast<size_t>(n))};
  for (size_t k = 0; k < static_cast<size_t>(n); ++k) {
    in.in("point", k);
    id.values[k] = static_cast<double>(in.read<std::uint64_t>("POINT3D_ID"));
    world[k].x = in.read<double>("X");
    world[k].y = in.read<double>("Y");
    world[k].z = in.read<double>("Z");
    cloud.colors[k].r = in.read<std::uint8_t>("R");
    cloud.colors[k].g = in.read<std::uint8_t>("G");
    cloud.colors[k].b = in.read<std::uint8_t>("B");
    error.values[k] = in.read<double>("ERROR");
    const std::uint64_t length = in.count("the track length", kTrackElementBytes);
    if (length > std::numeric_limits<std::uint32_t>::max()) in.fail("track length beyond 2^32 - 1");
    track.values[k] = static_cast<double>(length);
    in.skip(length * kTrackElementBytes, "the track");
  }
  in.in("point", n);
  in.expect_end();
  cloud.origin = choose_origin(world);
  cloud.positions = positions_relative_to(world, cloud.origin, source);
  cloud.extra = {std::move(id), std::move(error), std::move(track)};
  return cloud;
}

}  // namespace pointvis
