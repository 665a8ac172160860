// What the COLMAP readers share (src/io/colmap_model.h).
#include "colmap_model.h"

#include <algorithm>
#include <cmath>
#include <system_error>

#include "pointvis/colmap.h"
#include "pointvis/error.h"
#include "text_scan.h"

namespace pointvis::colmap {
namespace {

// COLMAP's CameraModelId values (src/colmap/sensor/models.h) for the models read.
constexpr ModelLayout kModels[] = {
    {"SIMPLE_PINHOLE", 0, "f, cx, cy", 3},
    {"PINHOLE", 1, "fx, fy, cx, cy", 4},
    {"SIMPLE_RADIAL", 2, "f, cx, cy, k", 4},
    {"RADIAL", 3, "f, cx, cy, k1, k2", 5},
    {"OPENCV", 4, "fx, fy, cx, cy, k1, k2, p1, p2", 8},
};

/// COLMAP's other models by id, named so the error can say "not supported" rather than "unknown".
constexpr std::string_view kUnsupportedModels[] = {
    "OPENCV_FISHEYE", "FULL_OPENCV", "FOV", "SIMPLE_RADIAL_FISHEYE", "RADIAL_FISHEYE", "THIN_PRISM_FISHEYE",
    "RAD_TAN_THIN_PRISM_FISHEYE", "SIMPLE_DIVISION", "DIVISION"};  // ids 5, 6, ... in this order

}  // namespace

const ModelLayout* find_model(std::string_view name, bool& known) {
  for (const ModelLayout& m : kModels)
    if (name == m.name) return &m;
  known = std::find(std::begin(kUnsupportedModels), std::end(kUnsupportedModels), name) != std::end(kUnsupportedModels);
  return nullptr;
}

const ModelLayout* find_model(int id, bool& known) {
  for (const ModelLayout& m : kModels)
    if (id == m.id) return &m;
  known = id >= 5 && id < 5 + static_cast<int>(std::size(kUnsupportedModels));
  return nullptr;
}

std::string supported_models() {
  std::string s;
  for (const ModelLayout& m : kModels) s += (s.empty() ? "" : ", ") + std::string(m.name);
  return s;
}

Camera intrinsics(const ModelLayout& layout, long long width, long long height, std::span<const double> p,
                  std::string& problem) {
  Camera c;
  problem.clear();
  if (width < 1 || height < 1 || width > kMaxImageSide || height > kMaxImageSide || width * height > kMaxImagePixels) {
    problem = "image size " + std::to_string(width) + "x" + std::to_string(height) + " is out of range; expected 1 to " +
              std::to_string(kMaxImageSide) + " pixels a side and at most " + std::to_string(kMaxImagePixels) +
              " pixels";
    return c;
  }
  c.width = static_cast<int>(width);
  c.height = static_cast<int>(height);
  const std::string_view model = layout.name;
  if (model == "SIMPLE_PINHOLE" || model == "SIMPLE_RADIAL" || model == "RADIAL") {
    c.fx = c.fy = p[0];
    c.cx = p[1];
    c.cy = p[2];
    if (model != "SIMPLE_PINHOLE") c.distortion.k1 = p[3];
    if (model == "RADIAL") c.distortion.k2 = p[4];
  } else {  // PINHOLE, OPENCV
    c.fx = p[0];
    c.fy = p[1];
    c.cx = p[2];
    c.cy = p[3];
    if (model == "OPENCV") {
      c.distortion.k1 = p[4];
      c.distortion.k2 = p[5];
      c.distortion.p1 = p[6];
      c.distortion.p2 = p[7];
    }
  }
  for (double v : p)
    if (!std::isfinite(v)) problem = std::string(layout.name) + " parameters (" + layout.params + ") hold a NaN or infinite value";
  if (problem.empty() && !(c.fx > 0 && c.fy > 0))
    problem = "focal length fx=" + text::number_text(c.fx) + ", fy=" + text::number_text(c.fy) +
              "; expected positive values";
  return c;
}

std::array<double, 16> pose(const std::array<double, 4>& q, const std::array<double, 3>& t, std::string& problem) {
  problem.clear();
  std::array<double, 16> m{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  for (double v : q)
    if (!std::isfinite(v)) problem = "quaternion QW QX QY QZ has a NaN or infinite component";
  for (double v : t)
    if (!std::isfinite(v)) problem = "translation TX TY TZ has a NaN or infinite component";
  if (!problem.empty()) return m;
  const double largest = std::max({std::abs(q[0]), std::abs(q[1]), std::abs(q[2]), std::abs(q[3])});
  if (largest == 0) {
    problem = "quaternion QW QX QY QZ is zero; expected a rotation (a non-zero quaternion)";
    return m;
  }
  double sum = 0;
  for (double v : q) sum += (v / largest) * (v / largest);
  const double norm = largest * std::sqrt(sum);
  if (!(norm >= kMinQuaternionNorm && norm <= kMaxQuaternionNorm)) {
    problem = "quaternion QW QX QY QZ has norm " + text::number_text(norm) + "; expected a unit quaternion (at least within " +
              text::number_text(kMinQuaternionNorm) + " to " + text::number_text(kMaxQuaternionNorm) + ")";
    return m;
  }
  const auto R = rotation_from_quaternion(q[0], q[1], q[2], q[3]);
  m = {R[0], R[1], R[2], t[0], R[3], R[4], R[5], t[1], R[6], R[7], R[8], t[2], 0, 0, 0, 1};
  return m;
}

std::filesystem::path model_folder(const std::filesystem::path& dir, const char* cameras_file) {
  std::error_code ec;
  for (const std::filesystem::path& p : {dir, dir / "sparse" / "0", dir / "0", dir / "sparse"})
    if (std::filesystem::is_regular_file(p / cameras_file, ec)) return p;
  return {};
}

}  // namespace pointvis::colmap
