// Camera JSON (format in include/pointvis/camera.h), through nlohmann-json (json_fields.h).
#include <charconv>
#include <cmath>
#include <sstream>

#include "camera_formats.h"
#include "json_fields.h"
#include "pointvis/camera.h"
#include "pointvis/camera_io.h"
#include "pointvis/error.h"
#include "pointvis/io.h"
#include "text_scan.h"

namespace pointvis {
namespace {

using json_fields::fail;
using json_fields::json;
using json_fields::Where;

constexpr std::string_view kCameraKeys[] = {
    "width", "height", "projection", "name", "comment",                                  // both forms
    "eye", "target", "up", "fov_y_deg", "ortho_height",                                  // look-at form
    "fx", "fy", "cx", "cy", "K", "world_to_camera", "camera_to_world", "convention", "distortion"};  // intrinsics
constexpr std::string_view kLookAtKeys[] = {"eye", "target", "up", "fov_y_deg", "ortho_height"};
constexpr std::string_view kPinholeKeys[] = {"fx", "fy", "cx", "cy", "K", "world_to_camera", "camera_to_world",
                                             "convention", "distortion"};
constexpr std::string_view kDistortionKeys[] = {"k1", "k2", "k3", "p1", "p2"};

std::string first_present(const json& obj, std::span<const std::string_view> keys) {
  for (std::string_view k : keys)
    if (obj.contains(k)) return std::string(k);
  return {};
}

Vec3d vec3(const json& obj, const char* key, const Where& where) {
  const std::vector<double> a = json_fields::matrix(obj, key, 1, 3, where);
  return {a[0], a[1], a[2]};
}

int image_side(const json& obj, const char* key, const Where& where) {
  if (!obj.contains(key)) fail(where, std::string("missing key \"") + key + "\" (image size in pixels)");
  return static_cast<int>(json_fields::whole_number(obj, key, 1, kMaxImageSide, where));
}

AxisConvention convention_of(const json& obj, const std::string& pose_key, const Where& where) {
  if (!obj.contains("convention")) {
    if (pose_key == "camera_to_world")
      fail(where, "key \"camera_to_world\" needs \"convention\": \"opencv\" (the camera looks along +z, y down) or "
                  "\"opengl\" (it looks along -z, y up, as NeRF and Blender write)");
    return AxisConvention::opencv;
  }
  const std::string c = json_fields::string(obj, "convention", where);
  if (c == "opencv") return AxisConvention::opencv;
  if (c == "opengl") return AxisConvention::opengl;
  fail(where, "key \"convention\" is " + text::quoted(c) + "; expected \"opencv\" or \"opengl\"");
}

// world_to_camera from "world_to_camera" or "camera_to_world": 4x4 or 3x4 ([R|t]), flat or nested.
std::array<double, 16> pose_of(const json& obj, const Where& where, CameraSet& set) {
  const bool w2c = obj.contains("world_to_camera"), c2w = obj.contains("camera_to_world");
  if (w2c && c2w) fail(where, "contradictory keys \"world_to_camera\" and \"camera_to_world\"; give one pose");
  if (!w2c && !c2w)
    fail(where, "missing key \"world_to_camera\" (or \"camera_to_world\" with \"convention\"): the intrinsics form "
                "needs a pose");
  const std::string key = w2c ? "world_to_camera" : "camera_to_world";
  const std::size_t rows = json_fields::matrix_rows(obj, key, 4, {4, 3});
  const std::vector<double> m = json_fields::matrix(obj, key, rows == 0 ? 4 : rows, 4, where);
  std::array<double, 16> a{};
  std::copy(m.begin(), m.begin() + 12, a.begin());
  if (rows == 4 && !(m[12] == 0 && m[13] == 0 && m[14] == 0 && m[15] == 1))
    fail(where, "key \"" + key + "\" last row is [" + text::number_text(m[12]) + " " + text::number_text(m[13]) + " " +
                    text::number_text(m[14]) + " " + text::number_text(m[15]) + "]; expected [0 0 0 1]");
  a[15] = 1;
  const AxisConvention convention = convention_of(obj, key, where);
  camera_formats::repair_rotation(a, key, where, set);
  return c2w ? world_to_camera_from_camera_to_world(a, convention) : world_to_camera_in_opencv_axes(a, convention);
}

void read_intrinsics(const json& obj, Camera& c, const Where& where) {
  const std::string scalar_key = first_present(obj, std::array<std::string_view, 4>{"fx", "fy", "cx", "cy"});
  if (obj.contains("K")) {
    if (!scalar_key.empty()) fail(where, "contradictory keys \"K\" and \"" + scalar_key + "\"; give K or fx, fy, cx, cy");
    const std::vector<double> k = json_fields::matrix(obj, "K", 3, 3, where);
    if (k[3] != 0 || k[6] != 0 || k[7] != 0 || k[8] != 1)
      fail(where, "key \"K\" must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]; its last two rows are [" +
                      text::number_text(k[3]) + " " + text::number_text(k[4]) + " " + text::number_text(k[5]) + "] [" +
                      text::number_text(k[6]) + " " + text::number_text(k[7]) + " " + text::number_text(k[8]) + "]");
    if (k[1] != 0) fail(where, "key \"K\" has skew " + text::number_text(k[1]) + " (row 0, column 1); expected 0");
    c.fx = k[0];
    c.cx = k[2];
    c.fy = k[4];
    c.cy = k[5];
    return;
  }
  for (const char* k : {"fx", "fy", "cx", "cy"})
    if (!obj.contains(k))
      fail(where, std::string("missing key \"") + k + "\" (the intrinsics form needs fx, fy, cx, cy or K, and a pose)");
  c.fx = json_fields::number(obj, "fx", where);
  c.fy = json_fields::number(obj, "fy", where);
  c.cx = json_fields::number(obj, "cx", where);
  c.cy = json_fields::number(obj, "cy", where);
}

Camera camera_from_object(const json& obj, const Where& where, std::string& name, CameraSet& set) {
  if (!obj.is_object()) fail(where, "expected a camera object {...}, got " + json_fields::describe(obj));
  json_fields::check_keys(obj, kCameraKeys, where);
  const std::string look_at_key = first_present(obj, kLookAtKeys);
  const std::string pinhole_key = first_present(obj, kPinholeKeys);
  if (!look_at_key.empty() && !pinhole_key.empty())
    fail(where, "contradictory keys \"" + look_at_key + "\" (look-at form) and \"" + pinhole_key +
                    "\" (intrinsics form); use one form");
  if (obj.contains("name")) name = json_fields::string(obj, "name", where);
  const int width = image_side(obj, "width", where);
  const int height = image_side(obj, "height", where);
  Projection projection = Projection::perspective;
  if (obj.contains("projection")) {
    const std::string p = json_fields::string(obj, "projection", where);
    if (p == "orthographic")
      projection = Projection::orthographic;
    else if (p != "perspective")
      fail(where, "key \"projection\" is " + text::quoted(p) + "; expected \"perspective\" or \"orthographic\"");
  }
  try {
    if (!pinhole_key.empty()) {
      Camera c;
      c.width = width;
      c.height = height;
      read_intrinsics(obj, c, where);
      c.world_to_camera = pose_of(obj, where, set);
      c.projection = projection;
      if (obj.contains("distortion")) {
        const json& d = obj.at("distortion");
        if (!d.is_object())
          fail(where, "key \"distortion\" is " + json_fields::describe(d) +
                          "; expected an object {\"k1\":..,\"k2\":..,\"k3\":..,\"p1\":..,\"p2\":..}");
        json_fields::check_keys(d, kDistortionKeys, where);
        for (const auto& [key, target] : {std::pair<const char*, double*>{"k1", &c.distortion.k1}, {"k2", &c.distortion.k2},
                                          {"k3", &c.distortion.k3}, {"p1", &c.distortion.p1}, {"p2", &c.distortion.p2}})
          if (d.contains(key)) *target = json_fields::number(d, key, where);
      }
      validate_camera(c);
      return c;
    }
    for (const char* k : {"eye", "target"})
      if (!obj.contains(k))
        fail(where, std::string("missing key \"") + k +
                        "\" (a camera needs eye and target, or fx, fy, cx, cy (or K) and world_to_camera)");
    LookAt la;
    la.width = width;
    la.height = height;
    la.eye = vec3(obj, "eye", where);
    la.target = vec3(obj, "target", where);
    if (obj.contains("up")) la.up = vec3(obj, "up", where);
    if (obj.contains("fov_y_deg")) la.fov_y_deg = json_fields::number(obj, "fov_y_deg", where);
    if (projection == Projection::orthographic) {
      if (!obj.contains("ortho_height"))
        fail(where, "missing key \"ortho_height\" (an orthographic look-at camera needs the world height it shows)");
      la.ortho_height = json_fields::number(obj, "ortho_height", where);
      // LookAt takes 0 to mean perspective; in a file it is a mistake.
      if (!(la.ortho_height > 0))
        fail(where, "key \"ortho_height\" = " + text::number_text(la.ortho_height) +
                        "; expected a positive number of world units");
    } else if (obj.contains("ortho_height")) {
      fail(where, "key \"ortho_height\" needs \"projection\": \"orthographic\"");
    }
    return make_look_at_camera(la);
  } catch (const Error& e) {
    if (e.kind() == ErrorKind::bad_argument) fail(where, e.message());
    throw;
  }
}

}  // namespace

void camera_formats::repair_rotation(std::array<double, 16>& transform, const std::string& key, const Where& where,
                                     CameraSet& set) {
  try {
    const double deviation = orthonormalize_rotation(transform);
    if (deviation > kRotationNoteThreshold)
      set.notes.push_back(where.source +
                          (where.element >= 0 ? ": " + where.element_name + " " + std::to_string(where.element) : "") +
                          ": the rotation block of \"" + key + "\" was off orthonormal by " +
                          text::number_text(deviation) + "; replaced by the nearest rotation");
  } catch (const Error& e) {
    fail(where, "key \"" + key + "\": " + e.message());
  }
}

CameraSet camera_formats::camera_json(const json& j, const std::string& source) {
  CameraSet set;
  set.format = CameraFileFormat::camera_json;
  auto add = [&](const json& obj, std::int64_t index) {
    NamedCamera named;
    named.camera = camera_from_object(obj, Where{source, index, "camera"}, named.name, set);
    set.cameras.push_back(std::move(named));
  };
  const json* list = j.is_array() ? &j : nullptr;
  if (j.is_object() && j.contains("cameras")) {
    if (j.size() != 1) {
      for (const auto& [key, value] : j.items())
        if (key != "cameras")
          fail(Where{source}, "key \"" + key + "\" beside \"cameras\"; expected {\"cameras\": [...]} alone");
    }
    list = &j.at("cameras");
    if (!list->is_array()) fail(Where{source}, "key \"cameras\" is " + json_fields::describe(*list) + "; expected a list");
  }
  if (list == nullptr) {
    add(j, -1);
    return set;
  }
  if (list->empty()) fail(Where{source}, "the camera list is empty; expected at least one camera");
  for (std::size_t i = 0; i < list->size(); ++i) add((*list)[i], static_cast<std::int64_t>(i));
  return set;
}

namespace {

std::string shortest(double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return {buf, r.ptr};
}

}  // namespace

Camera camera_from_json(const std::string& json_text, const std::string& source) {
  const json j = json_fields::parse(json_text, source);
  std::string name;
  CameraSet set;
  return camera_from_object(j, Where{source}, name, set);
}

CameraSet read_camera_json_set(const std::string& path) {
  return camera_formats::camera_json(json_fields::parse_file(path), path);
}

std::vector<Camera> read_cameras_json(const std::string& path) {
  std::vector<Camera> cams;
  for (NamedCamera& c : read_camera_json_set(path).cameras) cams.push_back(std::move(c.camera));
  return cams;
}

Camera read_camera_json(const std::string& path) {
  auto cams = read_cameras_json(path);
  if (cams.size() != 1)
    fail(Where{path}, "holds " + std::to_string(cams.size()) + " cameras; expected exactly one here");
  return cams.front();
}

std::string camera_to_json(const Camera& c) {
  std::ostringstream s;
  s << "{\"width\":" << c.width << ",\"height\":" << c.height << ",\"fx\":" << shortest(c.fx)
    << ",\"fy\":" << shortest(c.fy) << ",\"cx\":" << shortest(c.cx) << ",\"cy\":" << shortest(c.cy)
    << ",\"world_to_camera\":[";
  for (std::size_t i = 0; i < 16; ++i) s << (i ? "," : "") << shortest(c.world_to_camera[i]);
  s << "]";
  if (c.projection == Projection::orthographic) s << ",\"projection\":\"orthographic\"";
  if (c.distortion.any())
    s << ",\"distortion\":{\"k1\":" << shortest(c.distortion.k1) << ",\"k2\":" << shortest(c.distortion.k2)
      << ",\"k3\":" << shortest(c.distortion.k3) << ",\"p1\":" << shortest(c.distortion.p1)
      << ",\"p2\":" << shortest(c.distortion.p2) << "}";
  s << "}";
  return s.str();
}

}  // namespace pointvis
