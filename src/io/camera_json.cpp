// Camera JSON (format in include/pointvis/camera.h), through nlohmann-json.
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "pointvis/camera.h"
#include "pointvis/error.h"
#include "pointvis/io.h"

namespace pointvis {
namespace {

using nlohmann::json;

struct Context {
  std::string source;
  std::int64_t index = -1;  // position in a list, -1 for a single object
};

[[noreturn]] void fail(const Context& ctx, const std::string& message) {
  ErrorLocation w;
  w.file = ctx.source;
  w.element = ctx.index;
  if (ctx.index >= 0) w.element_name = "camera";
  throw Error(ErrorKind::bad_input, w, message);
}

double number(const json& obj, const char* key, const Context& ctx) {
  const json& v = obj.at(key);
  if (!v.is_number()) fail(ctx, std::string("key \"") + key + "\" must be a number, got " + v.dump());
  double d = v.get<double>();
  if (!std::isfinite(d)) fail(ctx, std::string("key \"") + key + "\" must be finite");
  return d;
}

int image_side(const json& obj, const char* key, const Context& ctx) {
  if (!obj.contains(key)) fail(ctx, std::string("missing key \"") + key + "\" (image size in pixels)");
  const json& v = obj.at(key);
  if (!v.is_number_integer() && !(v.is_number_float() && std::floor(v.get<double>()) == v.get<double>()))
    fail(ctx, std::string("key \"") + key + "\" must be a whole number of pixels, got " + v.dump());
  double d = v.get<double>();
  if (d < 1 || d > kMaxImageSide)
    fail(ctx, std::string("key \"") + key + "\" = " + v.dump() + " is out of range; expected 1.." +
                  std::to_string(kMaxImageSide));
  return static_cast<int>(d);
}

template <std::size_t N>
std::array<double, N> numbers(const json& obj, const char* key, const Context& ctx) {
  const json& v = obj.at(key);
  if (!v.is_array() || v.size() != N)
    fail(ctx, std::string("key \"") + key + "\" must be a list of " + std::to_string(N) + " numbers, got " + v.dump());
  std::array<double, N> out{};
  for (std::size_t i = 0; i < N; ++i) {
    if (!v[i].is_number()) fail(ctx, std::string("key \"") + key + "\" entry " + std::to_string(i) + " is not a number");
    out[i] = v[i].get<double>();
    if (!std::isfinite(out[i])) fail(ctx, std::string("key \"") + key + "\" entry " + std::to_string(i) + " is not finite");
  }
  return out;
}

Vec3d vec3(const json& obj, const char* key, const Context& ctx) {
  auto a = numbers<3>(obj, key, ctx);
  return {a[0], a[1], a[2]};
}

Camera camera_from_object(const json& obj, const Context& ctx) {
  if (!obj.is_object()) fail(ctx, "expected a camera object {...}, got " + obj.dump().substr(0, 80));
  static constexpr const char* kLookAtKeys[] = {"eye", "target", "up", "fov_y_deg", "ortho_height"};
  static constexpr const char* kPinholeKeys[] = {"fx", "fy", "cx", "cy", "world_to_camera", "distortion"};
  std::string look_at_key, pinhole_key;
  for (const char* k : kLookAtKeys)
    if (obj.contains(k) && look_at_key.empty()) look_at_key = k;
  for (const char* k : kPinholeKeys)
    if (obj.contains(k) && pinhole_key.empty()) pinhole_key = k;
  if (!look_at_key.empty() && !pinhole_key.empty())
    fail(ctx, "contradictory keys \"" + look_at_key + "\" (look-at form) and \"" + pinhole_key +
                  "\" (intrinsics form); use one form");
  int width = image_side(obj, "width", ctx);
  int height = image_side(obj, "height", ctx);
  Projection projection = Projection::perspective;
  if (obj.contains("projection")) {
    const json& p = obj.at("projection");
    if (p == "orthographic")
      projection = Projection::orthographic;
    else if (p != "perspective")
      fail(ctx, "key \"projection\" must be \"perspective\" or \"orthographic\", got " + p.dump());
  }
  try {
    if (!pinhole_key.empty()) {
      for (const char* k : {"fx", "fy", "cx", "cy", "world_to_camera"})
        if (!obj.contains(k)) fail(ctx, std::string("missing key \"") + k + "\" (intrinsics form needs fx, fy, cx, cy, world_to_camera)");
      Camera c;
      c.width = width;
      c.height = height;
      c.fx = number(obj, "fx", ctx);
      c.fy = number(obj, "fy", ctx);
      c.cx = number(obj, "cx", ctx);
      c.cy = number(obj, "cy", ctx);
      c.world_to_camera = numbers<16>(obj, "world_to_camera", ctx);
      c.projection = projection;
      if (obj.contains("distortion")) {
        const json& d = obj.at("distortion");
        if (!d.is_object()) fail(ctx, "key \"distortion\" must be an object {\"k1\":..,\"k2\":..,\"k3\":..,\"p1\":..,\"p2\":..}");
        for (const auto& [name, target] : {std::pair<const char*, double*>{"k1", &c.distortion.k1}, {"k2", &c.distortion.k2},
                                           {"k3", &c.distortion.k3}, {"p1", &c.distortion.p1}, {"p2", &c.distortion.p2}})
          if (d.contains(name)) *target = number(d, name, ctx);
      }
      validate_camera(c);
      return c;
    }
    for (const char* k : {"eye", "target"})
      if (!obj.contains(k))
        fail(ctx, std::string("missing key \"") + k +
                      "\" (a camera needs eye and target, or fx, fy, cx, cy and world_to_camera)");
    LookAt la;
    la.width = width;
    la.height = height;
    la.eye = vec3(obj, "eye", ctx);
    la.target = vec3(obj, "target", ctx);
    if (obj.contains("up")) la.up = vec3(obj, "up", ctx);
    if (obj.contains("fov_y_deg")) la.fov_y_deg = number(obj, "fov_y_deg", ctx);
    if (projection == Projection::orthographic) {
      if (!obj.contains("ortho_height"))
        fail(ctx, "missing key \"ortho_height\" (an orthographic look-at camera needs the world height it shows)");
      la.ortho_height = number(obj, "ortho_height", ctx);
    } else if (obj.contains("ortho_height")) {
      fail(ctx, "key \"ortho_height\" needs \"projection\": \"orthographic\"");
    }
    return make_look_at_camera(la);
  } catch (const Error& e) {
    if (e.kind() == ErrorKind::bad_argument) fail(ctx, e.message());
    throw;
  }
}

json parse(const std::string& text, const std::string& source) {
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    ErrorLocation w;
    w.file = source;
    w.byte_offset = static_cast<std::int64_t>(e.byte);
    throw Error(ErrorKind::bad_input, w, std::string("not valid JSON: ") + e.what());
  }
}

std::string read_text_file(const std::string& path) {
  auto bytes = read_file_bytes(path);
  return {reinterpret_cast<const char*>(bytes.data()), bytes.size()};
}

std::string shortest(double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return {buf, r.ptr};
}

}  // namespace

Camera camera_from_json(const std::string& json_text, const std::string& source) {
  json j = parse(json_text, source);
  return camera_from_object(j, {source, -1});
}

std::vector<Camera> read_cameras_json(const std::string& path) {
  json j = parse(read_text_file(path), path);
  std::vector<Camera> cams;
  if (j.is_array()) {
    if (j.empty()) fail({path, -1}, "the camera list is empty; expected at least one camera");
    for (std::size_t i = 0; i < j.size(); ++i) cams.push_back(camera_from_object(j[i], {path, static_cast<std::int64_t>(i)}));
  } else if (j.is_object() && j.contains("cameras")) {
    const json& list = j.at("cameras");
    if (!list.is_array() || list.empty()) fail({path, -1}, "key \"cameras\" must be a non-empty list of cameras");
    for (std::size_t i = 0; i < list.size(); ++i)
      cams.push_back(camera_from_object(list[i], {path, static_cast<std::int64_t>(i)}));
  } else {
    cams.push_back(camera_from_object(j, {path, -1}));
  }
  return cams;
}

Camera read_camera_json(const std::string& path) {
  auto cams = read_cameras_json(path);
  if (cams.size() != 1)
    fail({path, -1}, "holds " + std::to_string(cams.size()) + " cameras; expected exactly one here");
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
