// COLMAP text models (include/pointvis/colmap.h): cameras.txt and images.txt.
//
// Both files are read whole and split into lines and blank-separated tokens; every token is
// parsed with std::from_chars (no locale) and checked, and every failure names the file, the
// line and the field that was expected.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "pointvis/colmap.h"
#include "pointvis/error.h"
#include "pointvis/io.h"

namespace pointvis {
namespace {

namespace fs = std::filesystem;
using std::size_t;

constexpr bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

std::string_view trim(std::string_view s) {
  size_t first = 0;
  while (first < s.size() && is_blank(s[first])) ++first;
  size_t last = s.size();
  while (last > first && is_blank(s[last - 1])) --last;
  return s.substr(first, last - first);
}

/// Lines with their 1-based numbers; a final line without '\n' counts.
class Lines {
 public:
  explicit Lines(std::string_view text) : text_(text) {}
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    size_t end = text_.find('\n', pos_);
    if (end == std::string_view::npos) end = text_.size();
    line = trim(text_.substr(pos_, end - pos_));
    pos_ = end + 1;
    ++number_;
    return true;
  }
  std::int64_t number() const { return number_; }

 private:
  std::string_view text_;
  size_t pos_ = 0;
  std::int64_t number_ = 0;
};

struct Token {
  std::string_view text;
  size_t offset = 0;  ///< where it starts in its (trimmed) line
};

std::vector<Token> tokens_of(std::string_view line) {
  std::vector<Token> tokens;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_blank(line[i])) ++i;
    if (i == line.size()) break;
    size_t start = i;
    while (i < line.size() && !is_blank(line[i])) ++i;
    tokens.push_back({line.substr(start, i - start), start});
  }
  return tokens;
}

bool skipped(std::string_view line) { return line.empty() || line.front() == '#'; }

std::string shown_token(std::string_view token) {
  constexpr size_t kShown = 40;
  std::string s(token.substr(0, kShown));
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7F) c = '?';
  if (token.size() > kShown) s += "...";
  return "'" + s + "'";
}

/// A file and line, for the errors of one line.
struct At {
  const std::string& source;
  std::int64_t line;
  [[noreturn]] void fail(const std::string& message) const {
    ErrorLocation where;
    where.file = source;
    where.line = line;
    throw_bad_input(std::move(where), message);
  }
};

double parse_real(const At& at, std::string_view token, const std::string& field) {
  double value = 0;
  const char* first = token.data();
  const char* last = token.data() + token.size();
  // from_chars rejects a leading '+', which some writers emit.
  if (first != last && *first == '+') ++first;
  auto [ptr, ec] = std::from_chars(first, last, value);
  if (ec == std::errc::result_out_of_range)
    at.fail(field + " = " + shown_token(token) + " is out of range; expected a finite number");
  if (ec != std::errc() || ptr != last)
    at.fail(field + " = " + shown_token(token) + " is not a number; expected a finite number");
  if (!std::isfinite(value))
    at.fail(field + " = " + shown_token(token) + " is NaN or infinite; expected a finite number");
  return value;
}

int parse_count(const At& at, std::string_view token, const char* field) {
  long long value = 0;
  auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || ptr != token.data() + token.size() || value < 0 ||
      value > std::numeric_limits<int>::max())
    at.fail(std::string(field) + " = " + shown_token(token) + "; expected an integer in [0, " +
            std::to_string(std::numeric_limits<int>::max()) + "]");
  return static_cast<int>(value);
}

struct CameraEntry {
  std::string model;
  Camera intrinsics;  ///< pose left as identity
};

struct ModelLayout {
  const char* name;
  const char* params;  ///< for messages
  size_t count;
};

constexpr ModelLayout kModels[] = {
    {"SIMPLE_PINHOLE", "f, cx, cy", 3},
    {"PINHOLE", "fx, fy, cx, cy", 4},
    {"SIMPLE_RADIAL", "f, cx, cy, k", 4},
    {"RADIAL", "f, cx, cy, k1, k2", 5},
    {"OPENCV", "fx, fy, cx, cy, k1, k2, p1, p2", 8},
};

/// COLMAP's other models, named so the error can say "not supported" rather than "unknown".
constexpr std::string_view kUnsupportedModels[] = {
    "OPENCV_FISHEYE", "FULL_OPENCV", "FOV", "SIMPLE_RADIAL_FISHEYE", "RADIAL_FISHEYE",
    "THIN_PRISM_FISHEYE", "RAD_TAN_THIN_PRISM_FISHEYE", "SIMPLE_DIVISION", "DIVISION"};

std::string supported_list() {
  std::string s;
  for (const auto& m : kModels) s += (s.empty() ? "" : ", ") + std::string(m.name);
  return s;
}

void set_intrinsics(Camera& c, std::string_view model, const std::vector<double>& p) {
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
}

std::map<int, CameraEntry> parse_cameras(std::string_view text, const std::string& source) {
  std::map<int, CameraEntry> cameras;
  Lines lines(text);
  std::string_view line;
  while (lines.next(line)) {
    if (skipped(line)) continue;
    const At at{source, lines.number()};
    const auto tokens = tokens_of(line);
    if (tokens.size() < 4)
      at.fail("expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS...; got " + std::to_string(tokens.size()) + " fields");
    const int id = parse_count(at, tokens[0].text, "CAMERA_ID");
    const std::string_view model = tokens[1].text;
    const ModelLayout* layout = nullptr;
    for (const auto& m : kModels)
      if (model == m.name) layout = &m;
    if (layout == nullptr) {
      bool known = false;
      for (auto m : kUnsupportedModels) known = known || model == m;
      at.fail("camera model " + shown_token(model) + (known ? " is not supported" : " is unknown") + "; expected one of " +
              supported_list() + " (colmap image_undistorter writes PINHOLE cameras for undistorted images)");
    }
    const size_t got = tokens.size() - 4;
    if (got != layout->count)
      at.fail("camera model " + std::string(layout->name) + " has " + std::to_string(layout->count) +
              " parameters (" + layout->params + "); got " + std::to_string(got));
    CameraEntry entry;
    entry.model = layout->name;
    Camera& c = entry.intrinsics;
    c.width = parse_count(at, tokens[2].text, "WIDTH");
    c.height = parse_count(at, tokens[3].text, "HEIGHT");
    if (c.width < 1 || c.height < 1 || c.width > kMaxImageSide || c.height > kMaxImageSide ||
        static_cast<long long>(c.width) * c.height > kMaxImagePixels)
      at.fail("image size " + std::to_string(c.width) + "x" + std::to_string(c.height) + " is out of range; expected " +
              "1 to " + std::to_string(kMaxImageSide) + " pixels a side and at most " +
              std::to_string(kMaxImagePixels) + " pixels");
    std::vector<double> params;
    const std::string_view names = layout->params;  // "fx, fy, cx, cy"
    size_t name_start = 0;
    for (size_t i = 4; i < tokens.size(); ++i) {
      const size_t name_end = std::min(names.find(',', name_start), names.size());
      const std::string name(names.substr(name_start, name_end - name_start));
      name_start = name_end + 2;
      params.push_back(parse_real(at, tokens[i].text, layout->name + std::string(" parameter ") + name));
    }
    set_intrinsics(c, model, params);
    if (!(c.fx > 0 && c.fy > 0))
      at.fail("focal length fx=" + std::to_string(c.fx) + ", fy=" + std::to_string(c.fy) + "; expected positive values");
    if (!cameras.emplace(id, std::move(entry)).second)
      at.fail("CAMERA_ID " + std::to_string(id) + " appears twice; expected unique camera ids");
  }
  return cameras;
}

}  // namespace

std::array<double, 9> rotation_from_quaternion(double qw, double qx, double qy, double qz) {
  const double norm = std::sqrt(qw * qw + qx * qx + qy * qy + qz * qz);
  if (!std::isfinite(norm)) throw_bad_argument("quaternion has a NaN or infinite component");
  if (!(norm > 1e-12)) throw_bad_argument("quaternion is zero; expected a rotation (a non-zero quaternion)");
  const double w = qw / norm, x = qx / norm, y = qy / norm, z = qz / norm;
  return {1 - 2 * (y * y + z * z), 2 * (x * y - z * w),     2 * (x * z + y * w),
          2 * (x * y + z * w),     1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
          2 * (x * z - y * w),     2 * (y * z + x * w),     1 - 2 * (x * x + y * y)};
}

ColmapModel parse_colmap_text(std::string_view cameras_txt, std::string_view images_txt,
                              const std::string& cameras_source, const std::string& images_source) {
  const std::map<int, CameraEntry> cameras = parse_cameras(cameras_txt, cameras_source);
  ColmapModel model;
  std::set<int> image_ids;
  Lines lines(images_txt);
  std::string_view line;
  while (lines.next(line)) {
    if (skipped(line)) continue;
    const At at{images_source, lines.number()};
    const auto tokens = tokens_of(line);
    if (tokens.size() < 10)
      at.fail("expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME (10 fields); got " +
              std::to_string(tokens.size()));
    ColmapImage image;
    image.image_id = parse_count(at, tokens[0].text, "IMAGE_ID");
    const double qw = parse_real(at, tokens[1].text, "QW");
    const double qx = parse_real(at, tokens[2].text, "QX");
    const double qy = parse_real(at, tokens[3].text, "QY");
    const double qz = parse_real(at, tokens[4].text, "QZ");
    const double tx = parse_real(at, tokens[5].text, "TX");
    const double ty = parse_real(at, tokens[6].text, "TY");
    const double tz = parse_real(at, tokens[7].text, "TZ");
    image.camera_id = parse_count(at, tokens[8].text, "CAMERA_ID");
    image.name = std::string(trim(line.substr(tokens[9].offset)));
    if (!image_ids.insert(image.image_id).second)
      at.fail("IMAGE_ID " + std::to_string(image.image_id) + " appears twice; expected unique image ids");
    auto found = cameras.find(image.camera_id);
    if (found == cameras.end())
      at.fail("CAMERA_ID " + std::to_string(image.camera_id) + " is not in " + cameras_source +
              "; expected the id of a camera listed there");
    if (std::abs(qw) + std::abs(qx) + std::abs(qy) + std::abs(qz) == 0)
      at.fail("quaternion QW QX QY QZ is zero; expected a rotation (a non-zero quaternion)");
    image.model = found->second.model;
    image.camera = found->second.intrinsics;
    const auto R = rotation_from_quaternion(qw, qx, qy, qz);
    image.camera.world_to_camera = {R[0], R[1], R[2], tx, R[3], R[4], R[5], ty, R[6], R[7], R[8], tz, 0, 0, 0, 1};
    try {
      validate_camera(image.camera);
    } catch (const Error& e) {
      at.fail("image " + shown_token(image.name) + ": " + e.message());
    }

    // The points line follows unconditionally, as COLMAP reads it (it may be empty). It holds
    // X Y POINT3D_ID triples; anything else usually means the points lines were dropped and
    // the next image line would be taken for one.
    std::string_view points_line;
    if (lines.next(points_line)) {
      const size_t count = tokens_of(points_line).size();
      if (count % 3 != 0)
        At{images_source, lines.number()}.fail(
            "expected the 2D points line of image " + std::to_string(image.image_id) +
            " (X Y POINT3D_ID triples, possibly empty); got " + std::to_string(count) + " fields");
    }
    model.images.push_back(std::move(image));
  }
  return model;
}

ColmapModel read_colmap_text(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw_bad_input(in_file(dir), "not a folder; expected a COLMAP model folder holding cameras.txt and images.txt");
  const fs::path root(dir);
  const fs::path places[] = {root, root / "sparse" / "0", root / "0", root / "sparse"};
  auto has = [&ec](const fs::path& p) { return fs::is_regular_file(p, ec); };
  const fs::path* model_dir = nullptr;
  for (const auto& p : places)
    if (model_dir == nullptr && has(p / "cameras.txt")) model_dir = &p;
  auto binary_error = [](const fs::path& p) {
    throw_bad_input(in_file(p.string()),
                    "holds a binary COLMAP model (cameras.bin, images.bin), which is not read; convert it to text "
                    "with `colmap model_converter --input_path " + p.string() + " --output_path " + p.string() +
                        " --output_type TXT`");
  };
  if (model_dir == nullptr) {
    for (const auto& p : places)
      if (has(p / "cameras.bin") || has(p / "images.bin")) binary_error(p);
    throw_bad_input(in_file((root / "cameras.txt").string()),
                    "missing; expected a COLMAP text model (cameras.txt, images.txt) in " + dir +
                        " or in its sparse/0, 0 or sparse folder");
  }
  const fs::path cameras_path = *model_dir / "cameras.txt";
  const fs::path images_path = *model_dir / "images.txt";
  if (!has(images_path)) {
    if (has(*model_dir / "images.bin")) binary_error(*model_dir);
    throw_bad_input(in_file(images_path.string()),
                    "missing; expected images.txt beside " + cameras_path.string() + " (one pose per image)");
  }
  const auto cameras_bytes = read_file_bytes(cameras_path.string());
  const auto images_bytes = read_file_bytes(images_path.string());
  ColmapModel model = parse_colmap_text(
      std::string_view(reinterpret_cast<const char*>(cameras_bytes.data()), cameras_bytes.size()),
      std::string_view(reinterpret_cast<const char*>(images_bytes.data()), images_bytes.size()),
      cameras_path.string(), images_path.string());
  model.directory = model_dir->string();
  return model;
}

}  // namespace pointvis
