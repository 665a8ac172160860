// Depth images for the benchmark's RGB-D cases (scan_simulation.h): rendered from a mesh, read
// from 16-bit PNGs, fused into one cloud, and used as the ground truth of the views they came from.
#include <stb_image.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/scan_simulation.h"
#include "core/projection.h"

namespace pointvis {
namespace {

void check_perspective(const Camera& camera, const char* what) {
  validate_camera(camera);
  if (camera.projection != Projection::perspective || camera.distortion.any())
    throw_bad_argument(std::string(what) + ": only undistorted perspective cameras are supported");
}

void check_image(const DepthImage& image, const Camera& camera, const char* what) {
  if (image.width != camera.width || image.height != camera.height ||
      image.depth.size() != static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height))
    throw_bad_argument(std::string(what) + ": a " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                       " depth image (" + std::to_string(image.depth.size()) + " values) for a " +
                       std::to_string(camera.width) + "x" + std::to_string(camera.height) +
                       " camera; expected one value per pixel of the camera's image");
}

struct StbFree {
  void operator()(stbi_us* p) const { stbi_image_free(p); }
};

}  // namespace

DepthImage render_depth(const RayCaster& scene, const Camera& camera, int threads) {
  check_perspective(camera, "render_depth");
  const Vec3d eye = eye_position(camera);
  const Vec3d forward = view_direction(camera);
  std::vector<Vec3f> directions;
  directions.reserve(static_cast<std::size_t>(camera.width) * static_cast<std::size_t>(camera.height));
  for (int y = 0; y < camera.height; ++y)
    for (int x = 0; x < camera.width; ++x)
      directions.push_back(to_float(normalize(unproject(camera, x + 0.5, y + 0.5, 1.0) - eye)));
  const Vec3f origin = to_float(eye);
  const std::vector<float> hits = scene.first_hits({&origin, 1}, directions, threads);
  DepthImage image{camera.width, camera.height, std::vector<float>(hits.size(), 0.0f)};
  for (std::size_t i = 0; i < hits.size(); ++i)
    if (std::isfinite(hits[i])) image.depth[i] = static_cast<float>(hits[i] * dot(to_double(directions[i]), forward));
  return image;
}

ScanPoints fuse_depth_images(std::span<const DepthImage> images, std::span<const Camera> cameras, int stride) {
  if (images.size() != cameras.size())
    throw_bad_argument("fuse_depth_images: " + std::to_string(images.size()) + " depth images for " +
                       std::to_string(cameras.size()) + " cameras; expected one camera per image");
  if (stride < 1) throw_bad_argument("fuse_depth_images: stride = " + std::to_string(stride) + "; expected >= 1");
  ScanPoints scan;
  for (std::size_t k = 0; k < images.size(); ++k) {
    const DepthImage& image = images[k];
    const Camera& camera = cameras[k];
    check_perspective(camera, "fuse_depth_images");
    check_image(image, camera, "fuse_depth_images");
    for (int y = 0; y < image.height; y += stride)
      for (int x = 0; x < image.width; x += stride) {
        const float z = image.depth[static_cast<std::size_t>(y) * static_cast<std::size_t>(image.width) + static_cast<std::size_t>(x)];
        if (!std::isfinite(z)) throw_bad_argument("fuse_depth_images: a depth is NaN or infinite; expected 0 or a depth");
        if (!(z > 0)) continue;
        scan.cloud.positions.push_back(to_float(unproject(camera, x + 0.5, y + 0.5, z)));
        scan.sensor.push_back(static_cast<std::uint32_t>(k));
      }
    scan.sensor_positions.push_back(eye_position(camera));
  }
  return scan;
}

std::vector<std::uint8_t> depth_image_labels(const Camera& camera, const DepthImage& image,
                                             std::span<const Vec3f> positions, const DepthNoiseModel& noise,
                                             double band_sigmas) {
  validate_camera(camera);
  check_image(image, camera, "depth_image_labels");
  if (!(std::isfinite(band_sigmas) && band_sigmas > 0))
    throw_bad_argument("depth_image_labels: band_sigmas = " + std::to_string(band_sigmas) + "; expected a finite number > 0");
  const detail::ProjectionMatrix P = detail::projection_matrix(camera);
  std::vector<std::uint8_t> labels(positions.size(), kLabelUnscored);
  for (std::size_t i = 0; i < positions.size(); ++i) {
    std::uint32_t pixel = 0;
    float z = 0;
    if (!detail::project_to_pixel(P, camera.width, camera.height, positions[i], pixel, z)) continue;
    const double measured = image.depth[pixel];
    if (!(measured > 0)) continue;
    const double band = band_sigmas * std::sqrt(2.0) * noise.sigma(measured);
    const double difference = static_cast<double>(z) - measured;
    if (difference < -band) continue;
    labels[i] = difference <= band ? kLabelVisible : kLabelHidden;
  }
  return labels;
}

DepthImage read_depth_png(const std::string& path, double units_per_step) {
  if (!(std::isfinite(units_per_step) && units_per_step > 0))
    throw_bad_argument("read_depth_png: units_per_step must be a finite number > 0");
  const std::vector<std::byte> bytes = read_file_bytes(path);
  if (bytes.size() > static_cast<std::size_t>(INT32_MAX)) throw_bad_input(in_file(path), "file too large for a depth image");
  const auto* data = reinterpret_cast<const stbi_uc*>(bytes.data());
  const int size = static_cast<int>(bytes.size());
  if (!stbi_is_16_bit_from_memory(data, size))
    throw_bad_input(in_file(path), "not a 16-bit PNG; expected a 16-bit greyscale PNG of depth steps (0 = no depth)");
  int width = 0, height = 0, channels = 0;
  std::unique_ptr<stbi_us, StbFree> pixels(stbi_load_16_from_memory(data, size, &width, &height, &channels, 0));
  if (!pixels) {
    const char* reason = stbi_failure_reason();
    throw_bad_input(in_file(path), std::string("cannot decode the PNG: ") + (reason ? reason : "unknown reason"));
  }
  if (channels != 1)
    throw_bad_input(in_file(path), "the PNG has " + std::to_string(channels) + " channels; expected 1 (greyscale depth)");
  if (static_cast<long long>(width) * height > kMaxImagePixels || width > kMaxImageSide || height > kMaxImageSide)
    throw_bad_input(in_file(path), "the image is " + std::to_string(width) + "x" + std::to_string(height) + "; too large");
  DepthImage image{width, height, std::vector<float>(static_cast<std::size_t>(width) * static_cast<std::size_t>(height))};
  for (std::size_t i = 0; i < image.depth.size(); ++i)
    image.depth[i] = static_cast<float>(pixels.get()[i] * units_per_step);
  return image;
}

std::vector<Camera> read_trajectory_log(const std::string& path, const Camera& intrinsics) {
  std::ifstream in(path);
  if (!in) throw_bad_input(in_file(path), "cannot open the trajectory file");
  auto fail = [&](std::int64_t line, const std::string& message) {
    ErrorLocation where = in_file(path);
    where.line = line;
    throw_bad_input(where, message);
  };
  std::vector<Camera> cameras;
  std::string text;
  std::int64_t line = 0;
  auto next_line = [&]() {
    // Blank lines between blocks are skipped.
    while (std::getline(in, text)) {
      ++line;
      if (text.find_first_not_of(" \t\r") != std::string::npos) return true;
    }
    return false;
  };
  while (next_line()) {
    {
      std::istringstream header(text);
      long long a, b, c;
      std::string rest;
      if (!(header >> a >> b >> c) || (header >> rest))
        fail(line, "expected a frame header of three integers, got '" + text + "'");
    }
    double m[4][4];
    for (int r = 0; r < 4; ++r) {
      if (!next_line()) fail(line + 1, "the file ends inside a pose; expected 4 rows of 4 numbers after each header");
      std::istringstream row(text);
      std::string rest;
      for (int c = 0; c < 4; ++c)
        if (!(row >> m[r][c]) || !std::isfinite(m[r][c])) fail(line, "expected 4 finite numbers, got '" + text + "'");
      if (row >> rest) fail(line, "expected 4 numbers, got more: '" + text + "'");
    }
    if (m[3][0] != 0 || m[3][1] != 0 || m[3][2] != 0 || m[3][3] != 1)
      fail(line, "the last row of a pose must be 0 0 0 1");
    // Camera-to-world, OpenCV axes; the rotation made exact as every camera reader does
    // (camera.h: the file's digits leave it off by ~1e-4; clearly not a rotation is refused).
    std::array<double, 16> pose{};
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) pose[static_cast<std::size_t>(4 * r + c)] = m[r][c];
    try {
      orthonormalize_rotation(pose);
    } catch (const Error& e) {
      fail(line, "the pose's rotation block: " + e.message());
    }
    Camera camera = intrinsics;
    camera.world_to_camera = world_to_camera_from_camera_to_world(pose, AxisConvention::opencv);
    validate_camera(camera);
    cameras.push_back(camera);
  }
  if (cameras.empty()) throw_bad_input(in_file(path), "no pose in the trajectory file");
  return cameras;
}

}  // namespace pointvis
