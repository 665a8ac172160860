// The Python module `pointvis`: a thin shell over the library (STYLE.md habit 1), with the C++
// names unchanged. Arrays cross without copies where numpy already holds what the library wants
// (C-contiguous float32 N x 3 positions / normals, uint8 N x 3 colours); anything else is
// converted once (forcecast) and the copy lives only for the call. pointvis::Error becomes
// ValueError (bad_input, bad_argument) or OSError (write_failed) with the library's message.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "pointvis/camera.h"
#include "pointvis/colmap.h"
#include "pointvis/color_map.h"
#include "pointvis/colorize.h"
#include "pointvis/error.h"
#include "pointvis/eval.h"
#include "pointvis/io.h"
#include "pointvis/normals.h"
#include "pointvis/pipeline.h"
#include "pointvis/point_cloud.h"
#include "pointvis/render.h"
#include "pointvis/report.h"
#include "pointvis/sample.h"
#include "pointvis/stream.h"
#include "pointvis/visibility.h"

#ifndef POINTVIS_VERSION
#define POINTVIS_VERSION "unknown"
#endif

namespace py = pybind11;

namespace {

using pointvis::Rgb8;
using pointvis::Vec3d;
using pointvis::Vec3f;

// An N x 3 array of T as the library sees it, plus the numpy array that owns the memory.
template <class T>
struct Rows3 {
  py::array_t<T, py::array::c_style> array;
  std::size_t rows = 0;
};

std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    if (i > 0) s += ", ";
    s += std::to_string(a.shape(i));
  }
  if (a.ndim() == 1) s += ",";
  return s + ")";
}

// Zero-copy when `obj` already is a C-contiguous array of T; otherwise one converting copy.
template <class T>
Rows3<T> as_rows3(const py::handle& obj, const char* name) {
  using Exact = py::array_t<T, py::array::c_style>;
  using Converting = py::array_t<T, py::array::c_style | py::array::forcecast>;
  Rows3<T> out;
  if (Exact::check_(obj)) {
    out.array = py::reinterpret_borrow<Exact>(obj);
  } else {
    Converting converted = Converting::ensure(obj);
    if (!converted) {
      PyErr_Clear();
      throw py::value_error(std::string(name) + ": expected an N x 3 numeric array, got " +
                            std::string(py::str(py::type::of(obj).attr("__name__"))));
    }
    out.array = std::move(converted);
  }
  if (out.array.ndim() != 2 || out.array.shape(1) != 3)
    throw py::value_error(std::string(name) + ": expected shape (N, 3), got " + shape_text(out.array));
  out.rows = static_cast<std::size_t>(out.array.shape(0));
  return out;
}

std::span<const Vec3f> as_vec3f(const Rows3<float>& r) {
  static_assert(sizeof(Vec3f) == 3 * sizeof(float));
  return {reinterpret_cast<const Vec3f*>(r.array.data()), r.rows};
}

std::span<const Rgb8> as_rgb8(const Rows3<std::uint8_t>& r) {
  static_assert(sizeof(Rgb8) == 3);
  return {reinterpret_cast<const Rgb8*>(r.array.data()), r.rows};
}

// Optional per-point attribute: None gives an empty array; otherwise N rows, N = `expected`.
template <class T>
Rows3<T> optional_rows3(const py::object& obj, const char* name, std::size_t expected) {
  if (obj.is_none()) return {};
  Rows3<T> r = as_rows3<T>(obj, name);
  if (r.rows != expected)
    throw py::value_error(std::string(name) + ": expected " + std::to_string(expected) +
                          " rows (one per point), got shape " + shape_text(r.array));
  return r;
}

// A cloud given as arrays: N x 3 points, with normals and colours that are None (empty here) or
// one row per point.
struct CloudArrays {
  Rows3<float> positions, normals;
  Rows3<std::uint8_t> colors;
};

CloudArrays cloud_arrays(const py::object& points, const py::object& normals, const py::object& colors) {
  CloudArrays a;
  a.positions = as_rows3<float>(points, "points");
  a.normals = optional_rows3<float>(normals, "normals", a.positions.rows);
  a.colors = optional_rows3<std::uint8_t>(colors, "colors", a.positions.rows);
  return a;
}

// The library's view of the arrays (positions relative to `origin`); valid while `a` lives.
pointvis::PointsView points_view(const CloudArrays& a, Vec3d origin = {}) {
  return {as_vec3f(a.positions), as_vec3f(a.normals), as_rgb8(a.colors), origin};
}

// A vector handed to numpy without a copy: the capsule owns it.
template <class T>
py::array rows3_to_numpy(std::vector<T>&& rows, py::dtype dtype, std::size_t item_bytes) {
  auto* owned = new std::vector<T>(std::move(rows));
  py::capsule free_when_done(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  const auto n = static_cast<py::ssize_t>(owned->size());
  const auto item = static_cast<py::ssize_t>(item_bytes);
  return py::array(dtype, {n, py::ssize_t{3}}, {3 * item, item}, owned->data(), free_when_done);
}

py::array rows3_to_numpy(std::vector<Vec3f>&& rows) {
  return rows3_to_numpy(std::move(rows), py::dtype::of<float>(), sizeof(float));
}
py::array rows3_to_numpy(std::vector<Rgb8>&& rows) { return rows3_to_numpy(std::move(rows), py::dtype::of<std::uint8_t>(), 1); }

// A per-point attribute a cloud may lack (normals, colours): None when it has none.
template <class T>
py::object rows3_or_none(std::vector<T>&& rows) {
  return rows.empty() ? py::object(py::none()) : py::object(rows3_to_numpy(std::move(rows)));
}

// Runs a library call with the GIL released, so that other Python threads run meanwhile, and
// returns its result. The call must touch no Python object: its inputs are the C++ views taken
// before.
template <class Call>
auto without_gil(Call&& call) {
  py::gil_scoped_release unlocked;
  return call();
}

// What a points argument may be: an N x 3 array (anything numpy.asarray turns into one), the dict
// pointvis.read returns, or any object with a `points` attribute (an Open3D or trimesh PointCloud:
// duck-typed, so pointvis never imports Open3D). From a dict or such an object, `normals` and
// `colors` come along unless given; empty ones (Open3D's when the cloud has none) count as absent.
struct CloudArgs {
  py::object points, normals, colors;
};

bool has_rows(const py::object& o) { return !o.is_none() && py::len(o) > 0; }

CloudArgs cloud_args(const py::object& points, const py::object& normals, const py::object& colors) {
  CloudArgs out{points, normals, colors};
  py::object from;  // the dict or object the attributes come from
  if (py::isinstance<py::dict>(points)) {
    const py::dict d = py::reinterpret_borrow<py::dict>(points);
    if (!d.contains("positions")) throw py::value_error("points: a dict needs 'positions' (as pointvis.read returns)");
    out.points = d["positions"];
    if (normals.is_none() && d.contains("normals") && has_rows(d["normals"])) out.normals = d["normals"];
    if (colors.is_none() && d.contains("colors") && has_rows(d["colors"])) out.colors = d["colors"];
    return out;
  }
  if (py::isinstance<py::array>(points) || !py::hasattr(points, "points")) return out;
  const py::object asarray = py::module_::import("numpy").attr("asarray");
  out.points = asarray(points.attr("points"));
  if (normals.is_none() && py::hasattr(points, "normals")) {
    py::object n = asarray(points.attr("normals"));
    if (has_rows(n)) out.normals = n;
  }
  if (colors.is_none() && py::hasattr(points, "colors")) {
    py::object c = asarray(points.attr("colors"));
    if (has_rows(c)) out.colors = c;
  }
  return out;
}

// Colours as the library takes them: uint8 as they are; any other numbers through
// colors_from_numbers (floats in [0, 1] are Open3D's convention and scaled by 255; values outside
// any colour range are an error rather than a black or white cloud).
Rows3<std::uint8_t> color_rows(const py::object& obj, std::size_t expected) {
  if (obj.is_none()) return {};
  py::array a = py::array::ensure(obj);
  if (!a) {
    PyErr_Clear();
    throw py::value_error("colors: expected an N x 3 numeric array, got " + std::string(py::str(py::type::of(obj).attr("__name__"))));
  }
  if (a.dtype().is(py::dtype::of<std::uint8_t>())) return optional_rows3<std::uint8_t>(a, "colors", expected);
  const Rows3<double> numbers = optional_rows3<double>(a, "colors", expected);
  std::vector<Rgb8> rgb = pointvis::colors_from_numbers({numbers.array.data(), 3 * numbers.rows},
                                                        pointvis::ColorRange::automatic, "colors");
  Rows3<std::uint8_t> out;
  out.array = py::array_t<std::uint8_t, py::array::c_style>::ensure(
      rows3_to_numpy(std::move(rgb)));
  out.rows = numbers.rows;
  return out;
}

pointvis::Camera camera_from_keys(const py::kwargs& keys) {
  if (keys.contains("eye") && !keys.contains("target") && !keys.contains("world_to_camera"))
    throw py::value_error("Camera(eye=...) needs target=[x, y, z] (where it looks); to aim at a cloud and fit all of "
                          "it in view, use pointvis.Camera.framing(points, eye=[x, y, z])");
  // json.dumps, so numbers and lists mean exactly what they mean in a camera file; numpy arrays
  // are flattened row-major (a 4 x 4 world_to_camera becomes the file's 16 numbers) and numpy
  // scalars become Python numbers. The library then applies the file's rules and messages.
  py::cpp_function to_plain([](py::object o) -> py::object {
    if (py::isinstance<py::array>(o) && py::array(py::reinterpret_borrow<py::array>(o)).ndim() >= 1)
      return o.attr("ravel")().attr("tolist")();
    if (py::hasattr(o, "tolist")) return o.attr("tolist")();
    throw py::type_error("camera key of type " + std::string(py::str(py::type::of(o).attr("__name__"))) +
                         " is not a number, list or string");
  });
  const std::string text = py::module_::import("json").attr("dumps")(keys, py::arg("default") = to_plain).cast<std::string>();
  return pointvis::camera_from_json(text, "<pointvis.Camera keywords>");
}

// A camera from a dict (the JSON object), a JSON text (starting with '{'), or a file path.
pointvis::Camera camera_from_json_any(const py::object& source) {
  if (py::isinstance<py::dict>(source)) {
    const std::string text = py::module_::import("json").attr("dumps")(source).cast<std::string>();
    return pointvis::camera_from_json(text, "<camera dict>");
  }
  const std::string text = py::str(py::module_::import("os").attr("fspath")(source)).cast<std::string>();
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && text[first] == '{') return pointvis::camera_from_json(text, "<camera json text>");
  return pointvis::read_camera_json(text);
}

pointvis::Camera camera_framing(const py::object& points, const py::object& eye, int width, int height,
                                double fov_y_deg, std::array<double, 3> up) {
  const CloudArgs args = cloud_args(points, py::none(), py::none());
  const Rows3<float> p = as_rows3<float>(args.points, "points");
  const pointvis::Bounds box = pointvis::bounding_box(as_vec3f(p));
  if (eye.is_none()) return pointvis::frame_view(box, nullptr, width, height, fov_y_deg, {up[0], up[1], up[2]});
  const auto e = eye.cast<std::array<double, 3>>();
  const pointvis::Vec3d at{e[0], e[1], e[2]};
  return pointvis::frame_view(box, &at, width, height, fov_y_deg, {up[0], up[1], up[2]});
}

pointvis::VisibilityMode mode_from_name(const std::string& mode) {
  if (mode == "surface") return pointvis::VisibilityMode::surface;
  if (mode == "pixel") return pointvis::VisibilityMode::pixel;
  throw py::value_error("mode: expected \"surface\" or \"pixel\", got \"" + mode + "\"");
}

pointvis::GapMode gaps_from_name(const std::string& gaps) {
  if (gaps == "fill") return pointvis::GapMode::fill;
  if (gaps == "hide") return pointvis::GapMode::hide;
  if (gaps == "mark") return pointvis::GapMode::mark;
  throw py::value_error("gaps: expected \"fill\", \"hide\" or \"mark\", got \"" + gaps + "\"");
}

pointvis::VisibleMasksSettings visible_settings(const std::string& mode, double k, bool estimate_normals, int threads,
                                                double point_spacing, bool measure_noise = true) {
  if (threads < 0) throw py::value_error("threads: expected 0 (all cores) or a positive count, got " + std::to_string(threads));
  if (!(point_spacing >= 0) || !std::isfinite(point_spacing))
    throw py::value_error("point_spacing: expected 0 (estimate) or a positive number, got " + std::to_string(point_spacing));
  pointvis::VisibleMasksSettings settings;
  settings.visibility.point_spacing = point_spacing;
  settings.visibility.mode = mode_from_name(mode);
  settings.visibility.window.k = k;
  settings.visibility.threads = threads;
  settings.estimate_missing_normals = estimate_normals;
  settings.noise_follows_cloud = measure_noise;
  return settings;
}

// Per Python thread (the GIL is released, so calls from several threads run at once): the
// fast path's working memory, kept from call to call so that a view allocates nothing and never
// clears a whole image.
std::span<pointvis::VisibilityScratch> thread_scratch() {
  thread_local pointvis::VisibilityScratch scratch;
  return {&scratch, 1};
}

// origin=(x, y, z) of read()'s dict (PointCloud::origin): where the positions are, so that a camera
// in world coordinates meets them (in_local_frame). None: the positions are world coordinates.
// Three finite numbers (a tuple, list or array), else ValueError naming the argument (a plain
// cast raises RuntimeError, which says nothing about what was expected).
Vec3d three_numbers(const py::object& value, const char* name) {
  std::array<double, 3> xyz{};
  try {
    xyz = value.cast<std::array<double, 3>>();
  } catch (const py::cast_error&) {
    throw py::value_error(std::string(name) + " must be three numbers (x, y, z); got " +
                          py::repr(value).cast<std::string>());
  }
  const Vec3d v{xyz[0], xyz[1], xyz[2]};
  if (!pointvis::is_finite(v)) throw py::value_error(std::string(name) + " must be three finite numbers");
  return v;
}

Vec3d origin_of(const py::object& origin) { return origin.is_none() ? Vec3d{} : three_numbers(origin, "origin"); }

// sensors= (S x 3, world coordinates) and sensor_of_point= (N indices into them; may be left out
// for one sensor): where a scan without normals was measured from, so that its estimated normals
// face each point's sensor (ViewOrientation::toward_sensors, as `pointvis visible --sensors`).
// `held` keeps what the settings' spans point at.
struct SensorArgs {
  std::vector<Vec3d> positions;
  std::vector<std::uint32_t> of_point;
};
void take_sensors(const py::object& sensors, const py::object& sensor_of_point, std::size_t points, bool has_normals,
                  SensorArgs& held, pointvis::VisibleMasksSettings& settings) {
  if (sensors.is_none()) {
    if (!sensor_of_point.is_none()) throw py::value_error("sensor_of_point: give sensors=(S x 3 positions) too");
    return;
  }
  if (has_normals) throw py::value_error("sensors: they turn estimated normals, and normals= were given");
  if (!settings.estimate_missing_normals)
    throw py::value_error("sensors: they turn estimated normals, and estimate_normals=False estimates none");
  const Rows3<double> xyz = as_rows3<double>(sensors, "sensors");
  if (xyz.rows == 0) throw py::value_error("sensors: expected at least one sensor position");
  const double* v = xyz.array.data();
  for (std::size_t k = 0; k < xyz.rows; ++k) {
    held.positions.push_back({v[3 * k], v[3 * k + 1], v[3 * k + 2]});
    if (!pointvis::is_finite(held.positions.back()))
      throw py::value_error("sensors[" + std::to_string(k) + "]: expected three finite numbers");
  }
  if (sensor_of_point.is_none()) {
    if (xyz.rows > 1)
      throw py::value_error("sensor_of_point: " + std::to_string(xyz.rows) +
                            " sensors given; expected each point's index into them (N integers)");
    held.of_point.assign(points, 0);
  } else {
    const py::array a = py::array::ensure(sensor_of_point);
    if (!a || (a.dtype().kind() != 'i' && a.dtype().kind() != 'u'))
      throw py::type_error("sensor_of_point: expected an array of N integers (indices into sensors)");
    const auto idx = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(a);
    if (idx.ndim() != 1 || static_cast<std::size_t>(idx.shape(0)) != points)
      throw py::value_error("sensor_of_point: expected shape (" + std::to_string(points) + ",), got " + shape_text(idx));
    held.of_point.resize(points);
    for (std::size_t i = 0; i < points; ++i) {
      const std::int64_t k = idx.data()[i];
      if (k < 0 || static_cast<std::size_t>(k) >= xyz.rows)
        throw py::value_error("sensor_of_point[" + std::to_string(i) + "] = " + std::to_string(k) + ": expected 0 to " +
                              std::to_string(xyz.rows - 1) + " (an index into sensors)");
      held.of_point[i] = static_cast<std::uint32_t>(k);
    }
  }
  settings.normals.orientation = pointvis::ViewOrientation::toward_sensors;
  settings.normals.sensor_positions = held.positions;
  settings.normals.sensor_of_point = held.of_point;
}

// One view through the library's batch call (compute_visible_masks: normals chosen as the CLI
// chooses them, the fast path), its mask copied into the numpy array.
py::array_t<bool> visible(const py::object& points, const pointvis::Camera& camera, const py::object& normals,
                          const std::string& mode, double k, bool estimate_normals, int threads, double point_spacing,
                          const py::object& origin, bool measure_noise, const py::object& sensors,
                          const py::object& sensor_of_point) {
  const Vec3d where = origin_of(origin);
  static_assert(sizeof(bool) == sizeof(std::uint8_t));
  const CloudArgs args = cloud_args(points, normals, py::none());
  const Rows3<float> p = as_rows3<float>(args.points, "points");
  const Rows3<float> n = optional_rows3<float>(args.normals, "normals", p.rows);
  pointvis::VisibleMasksSettings settings =
      visible_settings(mode, k, estimate_normals, threads, point_spacing, measure_noise);
  SensorArgs held;
  take_sensors(sensors, sensor_of_point, p.rows, !args.normals.is_none(), held, settings);
  py::array_t<bool> out(static_cast<py::ssize_t>(p.rows));
  auto* dst = reinterpret_cast<std::uint8_t*>(out.mutable_data());
  {
    py::gil_scoped_release unlocked;
    pointvis::compute_visible_masks({as_vec3f(p), as_vec3f(n), {}, where}, {&camera, 1}, settings,
                                    [&](const pointvis::VisibleView& v) { std::copy(v.visible.begin(), v.visible.end(), dst); },
                                    thread_scratch())
        .rethrow_if_failed();
  }
  return out;
}

// The reference path, compute_visibility (all its per-stage outputs, then the mask), which
// visible() used before the fast path: kept, private, for the tests that compare the two.
py::array_t<bool> visible_reference(const py::object& points, const pointvis::Camera& camera, const py::object& normals,
                                    const std::string& mode, double k, bool estimate_normals, double point_spacing) {
  const Rows3<float> p = as_rows3<float>(points, "points");
  const Rows3<float> n = optional_rows3<float>(normals, "normals", p.rows);
  pointvis::VisibleMasksSettings settings = visible_settings(mode, k, estimate_normals, 1, point_spacing);
  settings.full_results = true;
  py::array_t<bool> out(static_cast<py::ssize_t>(p.rows));
  auto* dst = reinterpret_cast<std::uint8_t*>(out.mutable_data());
  {
    py::gil_scoped_release unlocked;
    pointvis::compute_visible_masks({as_vec3f(p), as_vec3f(n), {}}, {&camera, 1}, settings,
                                    [&](const pointvis::VisibleView& v) { std::copy(v.visible.begin(), v.visible.end(), dst); })
        .rethrow_if_failed();
  }
  return out;
}

// A Python list of pointvis.Camera, each checked (TypeError naming the entry otherwise).
std::vector<pointvis::Camera> camera_list(const py::list& cameras) {
  std::vector<pointvis::Camera> cams;
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    if (!py::isinstance<pointvis::Camera>(cameras[i]))
      throw py::type_error("cameras[" + std::to_string(i) + "]: expected a pointvis.Camera, got " +
                           std::string(py::str(py::type::of(cameras[i]).attr("__name__"))));
    cams.push_back(cameras[i].cast<pointvis::Camera>());
  }
  return cams;
}

// Many views of one cloud in one library call (compute_visible_masks, as `pointvis visible
// --cameras`): the normals estimated once for all of them (each view still turns them by its own
// votes, so a view's mask is the one visible() gives it alone), the point spacing and the spatial
// order once, several views at once on the threads. Rows are written from the worker threads, each
// view its own row. Returns a (views, N) bool array, or with packed=True the (views, ceil(N / 8))
// uint8 bits (as visible_file).
py::array visible_views(const py::object& points, const py::list& cameras, const py::object& normals,
                        const std::string& mode, double k, bool estimate_normals, int threads, double point_spacing,
                        const py::object& origin, bool packed, bool measure_noise, const py::object& sensors,
                        const py::object& sensor_of_point) {
  const Vec3d where = origin_of(origin);
  const CloudArgs args = cloud_args(points, normals, py::none());
  const Rows3<float> p = as_rows3<float>(args.points, "points");
  const Rows3<float> n = optional_rows3<float>(args.normals, "normals", p.rows);
  pointvis::VisibleMasksSettings settings =
      visible_settings(mode, k, estimate_normals, threads, point_spacing, measure_noise);
  SensorArgs held;
  take_sensors(sensors, sensor_of_point, p.rows, !args.normals.is_none(), held, settings);
  const std::vector<pointvis::Camera> cams = camera_list(cameras);
  const auto views = static_cast<py::ssize_t>(cams.size());
  const std::size_t row = packed ? (p.rows + 7) / 8 : p.rows;
  py::array out = packed ? py::array(py::array_t<std::uint8_t>({views, static_cast<py::ssize_t>(row)}))
                         : py::array(py::array_t<bool>({views, static_cast<py::ssize_t>(row)}));
  static_assert(sizeof(bool) == sizeof(std::uint8_t));
  auto* dst = static_cast<std::uint8_t*>(out.mutable_data());
  {
    py::gil_scoped_release unlocked;
    pointvis::compute_visible_masks(
        {as_vec3f(p), as_vec3f(n), {}, where}, cams, settings,
        [&](const pointvis::VisibleView& v) {
          std::uint8_t* to = dst + v.index * row;
          if (!packed) {
            std::copy(v.visible.begin(), v.visible.end(), to);
            return;
          }
          const std::string bits = pointvis::pack_mask_bits(v.visible);
          std::copy(bits.begin(), bits.end(), to);
        })
        .rethrow_if_failed();
  }
  return out;
}

// The masks of a cloud read from its file in chunks (stream_visible_masks, stream.h): the points
// are never held, only the masks, as packed bits while the run goes. Returns a (views, N) bool
// array, or with packed=True the (views, ceil(N / 8)) uint8 bits themselves (point i is bit i % 8
// of byte i / 8, least significant first: numpy.unpackbits(..., bitorder="little")).
py::array visible_file(const std::string& path, const py::list& cameras, const std::string& mode, double k, int threads,
                       double point_spacing, std::size_t chunk_points, bool packed) {
  if (threads < 0) throw py::value_error("threads: expected 0 (all cores) or a positive count, got " + std::to_string(threads));
  if (!(point_spacing >= 0) || !std::isfinite(point_spacing))
    throw py::value_error("point_spacing: expected 0 (estimate) or a positive number, got " + std::to_string(point_spacing));
  if (chunk_points == 0) throw py::value_error("chunk_points: expected a positive count");
  const std::vector<pointvis::Camera> cams = camera_list(cameras);
  pointvis::VisibilitySettings settings;
  settings.mode = mode_from_name(mode);
  settings.window.k = k;
  settings.threads = threads;
  settings.point_spacing = point_spacing;
  pointvis::StreamSettings stream;
  stream.chunk_points = chunk_points;
  std::vector<std::vector<std::uint8_t>> bits(cams.size());
  std::uint64_t points = 0;
  {
    py::gil_scoped_release unlocked;
    const pointvis::StreamStats stats = pointvis::stream_visible_masks(
        path, cams, settings,
        [&](const pointvis::MaskBits& m) {
          std::vector<std::uint8_t>& b = bits[m.view];
          b.resize(static_cast<std::size_t>((m.first + m.count + 7) / 8));
          std::copy(m.bytes.begin(), m.bytes.end(), b.begin() + static_cast<std::ptrdiff_t>(m.first / 8));
        },
        stream);
    points = stats.points;
  }
  const auto views = static_cast<py::ssize_t>(cams.size());
  const std::size_t row_bytes = static_cast<std::size_t>((points + 7) / 8);
  if (packed) {
    py::array_t<std::uint8_t> out({views, static_cast<py::ssize_t>(row_bytes)});
    auto rows = out.mutable_unchecked<2>();
    for (py::ssize_t v = 0; v < views; ++v) {
      const std::vector<std::uint8_t>& b = bits[static_cast<std::size_t>(v)];
      std::fill(&rows(v, 0), &rows(v, 0) + row_bytes, std::uint8_t{0});
      std::copy(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(std::min(b.size(), row_bytes)), &rows(v, 0));
    }
    return out;
  }
  static_assert(sizeof(bool) == sizeof(std::uint8_t));
  py::array_t<bool> out({views, static_cast<py::ssize_t>(points)});
  auto* dst = reinterpret_cast<std::uint8_t*>(out.mutable_data());
  for (std::size_t v = 0; v < bits.size(); ++v)
    for (std::uint64_t i = 0; i < points; ++i) {
      const std::size_t byte = static_cast<std::size_t>(i / 8);
      dst[v * points + i] = byte < bits[v].size() ? (bits[v][byte] >> (i % 8)) & 1 : 0;
    }
  return out;
}

double estimate_point_spacing(const py::object& points, std::size_t samples, std::uint64_t seed) {
  const Rows3<float> p = as_rows3<float>(points, "points");
  py::gil_scoped_release unlocked;
  return pointvis::estimate_point_spacing(as_vec3f(p), samples, seed);
}

py::array_t<std::uint32_t> spatial_order(const py::object& points) {
  const Rows3<float> p = as_rows3<float>(points, "points");
  if (p.rows > 0xFFFFFFFFull) throw py::value_error("points: more than 2^32 - 1 rows");
  std::vector<std::uint32_t> order = without_gil([&] { return pointvis::spatial_order(as_vec3f(p)); });
  if (order.empty()) return py::array_t<std::uint32_t>(0);
  auto* owned = new std::vector<std::uint32_t>(std::move(order));
  py::capsule free_when_done(owned, [](void* q) { delete static_cast<std::vector<std::uint32_t>*>(q); });
  return py::array_t<std::uint32_t>(static_cast<py::ssize_t>(owned->size()), owned->data(), free_when_done);
}

// What the CLI's render command draws (render_views): pixel-mode visibility, then the visible points,
// (fill) the inserted points, (mark) the window-hidden points in pink; estimated normals also shade.
py::array_t<std::uint8_t> image_to_numpy(const pointvis::Image& image) {
  py::array_t<std::uint8_t> out({static_cast<py::ssize_t>(image.height), static_cast<py::ssize_t>(image.width),
                                 py::ssize_t{3}});
  std::memcpy(out.mutable_data(), image.rgb.data(), image.rgb.size());
  return out;
}

// color_by: a bool array (a mask: visible / hidden) or numbers (viridis over their range).
pointvis::PointColoring coloring_from(const py::object& values, std::size_t expected, const std::string& title) {
  py::array a = py::array::ensure(values);
  if (!a || a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != expected) {
    PyErr_Clear();
    throw py::value_error("color_by: expected one value per point (" + std::to_string(expected) + "), got " +
                          (a ? "shape " + shape_text(a) : std::string(py::str(py::type::of(values).attr("__name__")))));
  }
  if (a.dtype().kind() == 'b') {
    const auto m = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(a);
    return pointvis::color_by_mask({m.data(), expected}, title);
  }
  const auto v = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!v) throw py::value_error("color_by: expected numbers or bools, got dtype " + std::string(py::str(a.dtype())));
  return pointvis::color_by_values({v.data(), expected}, title);
}

py::array_t<std::uint8_t> render(const py::object& points, const pointvis::Camera& camera, const py::object& normals,
                                 const py::object& colors, const std::string& gaps, int splat, bool shading,
                                 std::array<int, 3> background, bool estimate_normals, const py::object& color_by,
                                 const std::string& legend) {
  const CloudArgs args = cloud_args(points, normals, colors);
  const Rows3<float> p = as_rows3<float>(args.points, "points");
  const Rows3<float> n = optional_rows3<float>(args.normals, "normals", p.rows);
  Rows3<std::uint8_t> c = color_rows(args.colors, p.rows);
  if (splat < 0 || splat > 64) throw py::value_error("splat: expected 0 (from the point spacing) to 64, got " + std::to_string(splat));
  pointvis::PointColoring coloring;
  const bool colored = !color_by.is_none();
  if (colored) {
    coloring = coloring_from(color_by, p.rows, legend);
    c = {};
  }
  for (int v : background)
    if (v < 0 || v > 255) throw py::value_error("background: expected three integers in [0, 255], got " + std::to_string(v));
  pointvis::VisibleMasksSettings settings;
  settings.visibility.mode = pointvis::VisibilityMode::pixel;
  settings.visibility.gaps = gaps_from_name(gaps);
  settings.estimate_missing_normals = estimate_normals;
  pointvis::RenderSettings look;
  look.splat_size = splat;
  look.shading = shading;
  look.background = {static_cast<std::uint8_t>(background[0]), static_cast<std::uint8_t>(background[1]),
                     static_cast<std::uint8_t>(background[2])};
  if (colored) look.material.specular = 0;  // a highlight would shift the colours off the map
  const std::span<const Rgb8> rgb = colored ? std::span<const Rgb8>(coloring.colors) : as_rgb8(c);
  pointvis::Image image;
  {
    py::gil_scoped_release unlocked;
    pointvis::render_closed_views({as_vec3f(p), as_vec3f(n), rgb}, {&camera, 1}, settings, look,
                           [&](std::size_t, const pointvis::Image& drawn, const pointvis::VisibilityStats&) { image = drawn; })
        .rethrow_if_failed();
    if (colored) pointvis::draw_legend(image, coloring.legend);
  }
  return image_to_numpy(image);
}

py::array_t<std::uint8_t> preview(const py::object& points, const pointvis::Camera& camera, const py::object& mask,
                                  const py::object& normals, const py::object& colors, int splat, bool shading) {
  const CloudArgs args = cloud_args(points, normals, colors);
  const Rows3<float> p = as_rows3<float>(args.points, "points");
  const Rows3<float> n = optional_rows3<float>(args.normals, "normals", p.rows);
  const Rows3<std::uint8_t> c = color_rows(args.colors, p.rows);
  const auto m = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(mask);
  if (!m || m.ndim() != 1 || static_cast<std::size_t>(m.shape(0)) != p.rows) {
    PyErr_Clear();
    throw py::value_error("mask: expected one bool per point (" + std::to_string(p.rows) + ")");
  }
  if (splat < 0 || splat > 64) throw py::value_error("splat: expected 0 (from the point spacing) to 64, got " + std::to_string(splat));
  pointvis::RenderSettings look;
  look.splat_size = splat;
  look.shading = shading;
  pointvis::Image image;
  {
    py::gil_scoped_release unlocked;
    image = pointvis::render_mask_preview(camera, {as_vec3f(p), as_vec3f(n), as_rgb8(c)}, {m.data(), p.rows}, look);
  }
  return image_to_numpy(image);
}

void write_image(const std::string& path, const py::object& image);

py::dict sample(const std::string& mesh_path, std::size_t n, std::uint64_t seed, const std::string& normals) {
  pointvis::SampleSettings settings;
  settings.count = n;
  settings.seed = seed;
  if (normals == "face") settings.normals = pointvis::SampleNormals::face;
  else if (normals == "interpolated") settings.normals = pointvis::SampleNormals::interpolated;
  else throw py::value_error("normals: expected \"face\" or \"interpolated\", got \"" + normals + "\"");
  pointvis::PointCloud cloud = without_gil([&] { return pointvis::sample_mesh(pointvis::read_mesh(mesh_path), settings); });
  py::dict out;
  out["positions"] = rows3_to_numpy(std::move(cloud.positions));
  out["normals"] = rows3_to_numpy(std::move(cloud.normals));  // always (an array of 0 rows for 0 samples)
  out["colors"] = rows3_or_none(std::move(cloud.colors));
  return out;
}

py::dict read_cloud(const std::string& path) {
  pointvis::PointCloud cloud = without_gil([&] { return pointvis::read_point_cloud(path); });
  py::dict out;
  out["positions"] = rows3_to_numpy(std::move(cloud.positions));
  out["normals"] = rows3_or_none(std::move(cloud.normals));
  out["colors"] = rows3_or_none(std::move(cloud.colors));
  // Every other vertex property, by its name, in the type it was read as.
  py::dict properties;
  for (const pointvis::ScalarAttribute& a : cloud.extra) {
    py::array values;
    auto fill = [&](auto tag) {
      using T = decltype(tag);
      py::array_t<T> v(static_cast<py::ssize_t>(a.values.size()));
      T* d = v.mutable_data();
      for (std::size_t i = 0; i < a.values.size(); ++i) d[i] = static_cast<T>(a.values[i]);
      values = v;
    };
    switch (a.type) {
      case pointvis::ScalarType::int8: fill(std::int8_t{}); break;
      case pointvis::ScalarType::uint8: fill(std::uint8_t{}); break;
      case pointvis::ScalarType::int16: fill(std::int16_t{}); break;
      case pointvis::ScalarType::uint16: fill(std::uint16_t{}); break;
      case pointvis::ScalarType::int32: fill(std::int32_t{}); break;
      case pointvis::ScalarType::uint32: fill(std::uint32_t{}); break;
      case pointvis::ScalarType::float32: fill(float{}); break;
      case pointvis::ScalarType::float64: fill(double{}); break;
    }
    properties[py::str(a.name)] = values;
  }
  out["properties"] = properties;
  py::array_t<double> origin(3);
  origin.mutable_data()[0] = cloud.origin.x;
  origin.mutable_data()[1] = cloud.origin.y;
  origin.mutable_data()[2] = cloud.origin.z;
  out["origin"] = origin;
  return out;
}

py::array estimate_normals(const py::object& points, int k, const py::object& sensor, double radius, int threads) {
  const Rows3<float> p = as_rows3<float>(points, "points");
  pointvis::NormalSettings settings;
  settings.k = k;
  settings.radius = radius;
  settings.threads = threads;
  if (!sensor.is_none()) {
    const Vec3d xyz = three_numbers(sensor, "sensor");
    settings.orientation = pointvis::NormalOrientation::toward_viewpoint;
    settings.viewpoint = xyz;
  }
  pointvis::NormalEstimate estimate = without_gil([&] { return pointvis::estimate_normals(as_vec3f(p), settings); });
  return rows3_to_numpy(std::move(estimate.normals));
}

// ---- colouring from photos (colorize.h, colmap.h) ------------------------------------------------

py::dict camera_entry(const pointvis::ColmapImage& e) {
  return py::dict(py::arg("name") = e.name, py::arg("image_id") = e.image_id, py::arg("camera_id") = e.camera_id,
                  py::arg("model") = e.model, py::arg("camera") = e.camera);
}

py::list read_colmap(const std::string& dir) {
  const pointvis::ColmapModel model = without_gil([&] { return pointvis::read_colmap_text(dir); });
  py::list out;
  for (const auto& e : model.images) out.append(camera_entry(e));
  return out;
}

// An H x W x 3 uint8 array as the library's Image (one copy: Image owns its pixels). Other dtypes
// are refused rather than cast, so a float image in [0, 1] is not silently read as black.
pointvis::Image image_from_array(const py::handle& obj, const std::string& name) {
  py::array a = py::array::ensure(obj);
  if (!a) {
    PyErr_Clear();
    throw py::value_error(name + ": expected an H x W x 3 uint8 array, got " +
                          std::string(py::str(py::type::of(obj).attr("__name__"))));
  }
  if (a.ndim() != 3 || a.shape(2) != 3)
    throw py::value_error(name + ": expected shape (H, W, 3), got " + shape_text(a));
  if (!a.dtype().is(py::dtype::of<std::uint8_t>()))
    throw py::value_error(name + ": expected dtype uint8, got " + std::string(py::str(a.dtype())));
  const auto c = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(a);
  pointvis::Image image;
  image.height = static_cast<int>(a.shape(0));
  image.width = static_cast<int>(a.shape(1));
  image.rgb.assign(c.data(), c.data() + c.size());
  return image;
}

void write_image(const std::string& path, const py::object& image) {
  const pointvis::Image img = image_from_array(image, "image");
  py::gil_scoped_release unlocked;
  pointvis::write_image(path, img);
}

pointvis::ColorizeSettings colorize_settings(int margin, double k, double border, std::array<int, 3> unseen_color,
                                             bool flag_unseen, int threads, bool estimate_normals) {
  if (threads < 0) throw py::value_error("threads: expected 0 (all cores) or a positive count, got " + std::to_string(threads));
  for (int v : unseen_color)
    if (v < 0 || v > 255) throw py::value_error("unseen_color: expected three integers in [0, 255], got " + std::to_string(v));
  pointvis::ColorizeSettings s;
  s.occlusion_margin_px = margin;
  s.visibility.window.k = k;
  s.visibility.threads = threads;
  s.border_px = border;
  s.unseen_color = {static_cast<std::uint8_t>(unseen_color[0]), static_cast<std::uint8_t>(unseen_color[1]),
                    static_cast<std::uint8_t>(unseen_color[2])};
  s.flag_unseen = flag_unseen;
  s.estimate_missing_normals = estimate_normals;
  return s;
}

// The keywords of colorize and colorize_colmap that colorize_settings reads, after the cloud's
// normals and colours, with ColorizeSettings' defaults (the CLI's).
auto colorize_keywords() {
  const pointvis::ColorizeSettings defaults;
  const Rgb8 unseen = defaults.unseen_color;
  return std::make_tuple(py::arg("normals") = py::none(), py::arg("colors") = py::none(),
                         py::arg("estimate_normals") = defaults.estimate_missing_normals,
                         py::arg("margin") = defaults.occlusion_margin_px, py::arg("k") = defaults.visibility.window.k,
                         py::arg("border") = defaults.border_px,
                         py::arg("unseen_color") = std::array<int, 3>{unseen.r, unseen.g, unseen.b},
                         py::arg("flag_unseen") = defaults.flag_unseen);
}

py::dict view_stats(const pointvis::ColorizeViewStats& s) {
  return py::dict(py::arg("visible") = s.visible, py::arg("coloured") = s.coloured,
                  py::arg("near_border") = s.near_border, py::arg("occlusion_edge") = s.occlusion_edge,
                  py::arg("ms") = s.ms);
}

py::dict colorize_result(pointvis::ColorizeResult&& r, py::list per_view) {
  py::dict out;
  const auto n = static_cast<py::ssize_t>(r.views.size());
  out["colors"] = rows3_to_numpy(std::move(r.colors));
  py::array_t<std::uint16_t> views(n);
  if (n > 0) std::memcpy(views.mutable_data(), r.views.data(), r.views.size() * sizeof(std::uint16_t));
  py::array_t<bool> coloured(n);
  bool* dst = coloured.mutable_data();
  for (py::ssize_t i = 0; i < n; ++i) dst[i] = r.coloured[static_cast<std::size_t>(i)] != 0;
  out["views"] = views;
  out["coloured"] = coloured;
  out["coloured_count"] = r.coloured_count;
  out["per_view"] = per_view;
  out["warnings"] = py::cast(r.warnings);
  return out;
}

py::dict colorize(const py::object& points, const py::list& cameras, const py::list& images, const py::object& normals,
                  const py::object& colors, bool estimate_normals, int margin, double k, double border,
                  std::array<int, 3> unseen_color, bool flag_unseen, int threads) {
  const CloudArrays cloud = cloud_arrays(points, normals, colors);
  const pointvis::ColorizeSettings settings =
      colorize_settings(margin, k, border, unseen_color, flag_unseen, threads, estimate_normals);
  if (cameras.size() != images.size())
    throw py::value_error("cameras and images: expected one image per camera, got " + std::to_string(cameras.size()) +
                          " cameras and " + std::to_string(images.size()) + " images");
  std::vector<pointvis::Camera> cams;
  std::vector<pointvis::Image> imgs;
  cams.reserve(cameras.size());
  imgs.reserve(images.size());
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    const std::string index = std::to_string(i);
    if (!py::isinstance<pointvis::Camera>(cameras[i]))
      throw py::type_error("cameras[" + index + "]: expected a pointvis.Camera, got " +
                           std::string(py::str(py::type::of(cameras[i]).attr("__name__"))));
    cams.push_back(cameras[i].cast<pointvis::Camera>());
    imgs.push_back(image_from_array(images[i], "images[" + index + "]"));
    const pointvis::Camera& cam = cams.back();
    const pointvis::Image& img = imgs.back();
    if (img.width != cam.width || img.height != cam.height)
      throw py::value_error("images[" + index + "]: expected shape (" + std::to_string(cam.height) + ", " +
                            std::to_string(cam.width) + ", 3), the size of cameras[" + index + "] (" +
                            std::to_string(cam.width) + "x" + std::to_string(cam.height) + "), got " +
                            shape_text(py::array::ensure(images[i])));
  }
  pointvis::ColorizeResult result =
      without_gil([&] { return pointvis::colorize(points_view(cloud), cams, imgs, settings); });
  py::list per_view;
  for (const auto& s : result.per_view) per_view.append(view_stats(s));
  return colorize_result(std::move(result), per_view);
}

// The CLI's `colorize` without the file at either end: one colorize_colmap call.
py::dict colorize_colmap(const py::object& points, const std::string& colmap_dir, const std::string& images_dir,
                         const py::object& normals, const py::object& colors, bool estimate_normals, int margin,
                         double k, double border, std::array<int, 3> unseen_color, bool flag_unseen, bool skip_missing,
                         int threads, bool allow_outside_folder) {
  const CloudArrays cloud = cloud_arrays(points, normals, colors);
  const pointvis::ColorizeSettings settings =
      colorize_settings(margin, k, border, unseen_color, flag_unseen, threads, estimate_normals);
  pointvis::ColmapPhotoSettings photos;
  photos.skip_missing = skip_missing;
  photos.allow_outside_folder = allow_outside_folder;
  pointvis::ColmapColorizeResult result = without_gil([&] {
    return pointvis::colorize_colmap(points_view(cloud), colmap_dir, images_dir, settings, photos);
  });
  py::list per_view;
  for (std::size_t v = 0; v < result.images.size(); ++v) {
    py::dict d = view_stats(result.colors.per_view[v]);
    d["name"] = result.images[v].name;
    d["image_id"] = result.images[v].image_id;
    d["skipped"] = result.colors.per_view[v].skipped;
    per_view.append(d);
  }
  return colorize_result(std::move(result.colors), per_view);
}

void write_cloud(const std::string& path, const py::object& points, const py::object& normals, const py::object& colors,
                 const py::object& origin) {
  const Vec3d where = origin_of(origin);
  const CloudArrays arrays = cloud_arrays(points, normals, colors);
  const pointvis::PointsView given = points_view(arrays, where);
  py::gil_scoped_release unlocked;
  pointvis::PointCloud cloud;
  cloud.positions.assign(given.positions.begin(), given.positions.end());
  cloud.normals.assign(given.normals.begin(), given.normals.end());
  cloud.colors.assign(given.colors.begin(), given.colors.end());
  cloud.origin = given.origin;
  pointvis::write_point_cloud(path, cloud);
}

}  // namespace

PYBIND11_MODULE(pointvis, m) {
  m.doc() = "Which points of a point cloud a camera sees, and pictures of what it sees (pointvis).";
  m.attr("__version__") = POINTVIS_VERSION;
  // The library's default mode, by its Python name (mode_from_name's).
  const std::string default_mode = pointvis::visibility_mode_name(pointvis::VisibilitySettings{}.mode);

  py::register_exception_translator([](std::exception_ptr thrown) {
    try {
      if (thrown) std::rethrow_exception(thrown);
    } catch (const pointvis::Error& e) {
      PyErr_SetString(e.kind() == pointvis::ErrorKind::write_failed ? PyExc_OSError : PyExc_ValueError, e.what());
    }
  });

  py::class_<pointvis::Camera>(m, "Camera",
                               "A pinhole (or orthographic) camera. Keywords are exactly the keys of the camera "
                               "JSON: width, height, eye, target, up, fov_y_deg, projection, ortho_height, or "
                               "width, height, fx, fy, cx, cy, world_to_camera, distortion.")
      .def(py::init(&camera_from_keys))
      .def_static("from_json", &camera_from_json_any, py::arg("source"),
                  "A camera from JSON: a dict (the JSON object, e.g. json.load's result), a JSON text "
                  "starting with '{', or the path of a camera file (str or os.PathLike). The keys and "
                  "rules are the camera file's (docs/cli.md); an unknown key is an error naming the "
                  "nearest valid one.")
      .def_static("framing", &camera_framing, py::arg("points"), py::arg("eye") = py::none(), py::arg("width") = 1024,
                  py::arg("height") = 1024, py::arg("fov_y_deg") = 40.0, py::arg("up") = std::array<double, 3>{0, 1, 0},
                  "A look-at camera (default 1024 x 1024, 40 degrees) aimed at the centre of the points' "
                  "bounding box that shows all of it (frame_view). eye=[x, y, z]: from there when the whole "
                  "box is in view from there, else from the nearest point on the same line from the centre "
                  "where it is. eye=None: the default side view of `pointvis render` (a y-up model seen from "
                  "a little above). points: as in visible().")
      .def("to_json", [](const pointvis::Camera& c) { return pointvis::camera_to_json(c); },
           "The intrinsics form, which round-trips any camera.")
      .def_property_readonly("width", [](const pointvis::Camera& c) { return c.width; })
      .def_property_readonly("height", [](const pointvis::Camera& c) { return c.height; })
      .def_property_readonly("fx", [](const pointvis::Camera& c) { return c.fx; })
      .def_property_readonly("fy", [](const pointvis::Camera& c) { return c.fy; })
      .def_property_readonly("cx", [](const pointvis::Camera& c) { return c.cx; })
      .def_property_readonly("cy", [](const pointvis::Camera& c) { return c.cy; })
      .def_property_readonly("projection", [](const pointvis::Camera& c) {
        return c.projection == pointvis::Projection::orthographic ? "orthographic" : "perspective";
      })
      .def_property_readonly("world_to_camera", [](const pointvis::Camera& c) {
        py::array_t<double> out({py::ssize_t{4}, py::ssize_t{4}});
        std::memcpy(out.mutable_data(), c.world_to_camera.data(), sizeof(c.world_to_camera));
        return out;
      }, "4 x 4 float64, row-major [R t; 0 0 0 1]: p_cam = R p_world + t (OpenCV frame, +z forward).")
      .def_property_readonly("eye", [](const pointvis::Camera& c) {
        const pointvis::Vec3d e = pointvis::eye_position(c);
        py::array_t<double> out(3);
        double* d = out.mutable_data();
        d[0] = e.x;
        d[1] = e.y;
        d[2] = e.z;
        return out;
      }, "Camera centre in world coordinates (eye_position).")
      .def("__repr__", [](const pointvis::Camera& c) {
        return "<pointvis.Camera " + std::to_string(c.width) + "x" + std::to_string(c.height) + ">";
      });

  m.def("read", &read_cloud, py::arg("path"),
        "Reads a point cloud by extension (PLY, LAS, PCD, XYZ/TXT/CSV/PTS text, OBJ). Returns a dict: "
        "positions (N x 3 float32, relative to origin), normals (N x 3 float32 or None), colors (N x 3 "
        "uint8 or None), properties (dict: every other vertex property by name, e.g. intensity, "
        "classification, view_count, as 1-D arrays of the type it was stored as), origin (3 float64): "
        "point i is at origin + positions[i] in world coordinates (large for georeferenced LAS; pass it "
        "as origin= to visible and write, whose cameras are in world coordinates).");
  m.def("visible", &visible, py::arg("points"), py::arg("camera"), py::arg("normals") = py::none(),
        py::arg("mode") = default_mode, py::arg("k") = 20.0, py::arg("estimate_normals") = true, py::arg("threads") = 0,
        py::arg("point_spacing") = 0.0, py::arg("origin") = py::none(), py::arg("measure_noise") = true,
        py::arg("sensors") = py::none(), py::arg("sensor_of_point") = py::none(),
        "Per point, whether the camera sees it (bool array of length N). mode: \"surface\" (every point "
        "on the visible surface) or \"pixel\" (the paper's rule, at most one point per pixel). k: the "
        "window filter's depth-jump factor. normals=None with estimate_normals=True: normals are "
        "estimated and turned to face what the camera sees, as `pointvis visible` does (on a noisy cloud "
        "the points are also fitted to their surface), so back points are removed; estimated again on "
        "every call: for many views of one cloud, visible_views estimates once. estimate_normals=False: "
        "back-point removal is skipped. threads: worker threads (0 = all cores, 1 = the calling thread); "
        "the mask is the same for any count. point_spacing: surface mode's median nearest-neighbour spacing "
        "(0 = estimate_point_spacing(points) on every call; pass it for many views of one cloud). "
        "measure_noise: in surface mode, a cloud with normals that is noisy is measured as one without "
        "normals (its thickness, surface and neighbours; its normals kept for back-point removal), as "
        "`pointvis visible` does; False takes it as given (`--no-measure-noise`). sensors: for a scan "
        "without normals, where it was measured from (S x 3, world coordinates), with sensor_of_point "
        "(N integers, each point's index into sensors; not needed for one sensor): the estimated "
        "normals then face the sensor that measured each point instead of being voted by the view "
        "(`pointvis visible --sensors`). Runs "
        "the library's fast path (compute_visible_mask), whose mask equals compute_visibility's entry by entry. C-contiguous float32 N x 3 arrays are used "
        "without a copy; other dtypes or layouts are converted. The GIL is released while it runs.");
  m.def("visible_views", &visible_views, py::arg("points"), py::arg("cameras"), py::arg("normals") = py::none(),
        py::arg("mode") = default_mode, py::arg("k") = 20.0, py::arg("estimate_normals") = true, py::arg("threads") = 0,
        py::arg("point_spacing") = 0.0, py::arg("origin") = py::none(), py::arg("packed") = false,
        py::arg("measure_noise") = true, py::arg("sensors") = py::none(), py::arg("sensor_of_point") = py::none(),
        "Per camera and point, whether the camera sees it: a (len(cameras), N) bool array, or with packed=True "
        "the (len(cameras), ceil(N / 8)) uint8 bits (point i is bit i % 8 of byte i // 8: "
        "numpy.unpackbits(bits, axis=1, bitorder=\"little\")[:, :N]), 8 times smaller. cameras: a list of "
        "pointvis.Camera. One library call for all the views, as `pointvis visible --cameras`: normals (when "
        "estimated), the point spacing and the point order are worked out once, and several views run at once; "
        "each row is the mask visible(points, camera, ...) gives that camera alone. Other arguments as in "
        "visible(). The GIL is released while it runs.");
  m.def("_visible_reference", &visible_reference, py::arg("points"), py::arg("camera"), py::arg("normals") = py::none(),
        py::arg("mode") = default_mode, py::arg("k") = 20.0, py::arg("estimate_normals") = true,
        py::arg("point_spacing") = 0.0,
        "visible() through compute_visibility, single-threaded (the path visible() took before the fast "
        "path); for tests. Same arguments and result as visible().");
  m.def("visible_file", &visible_file, py::arg("path"), py::arg("cameras"), py::arg("mode") = default_mode,
        py::arg("k") = 20.0, py::arg("threads") = 0, py::arg("point_spacing") = 0.0,
        py::arg("chunk_points") = std::size_t{1} << 20, py::arg("packed") = false,
        "Per camera and point, whether the camera sees it, for a cloud file read in chunks and never held "
        "whole (.ply, .las, .xyz; the library's streamed path, as `pointvis visible --stream`): memory is the "
        "per-view buffers and the masks. cameras: a list of pointvis.Camera. Returns a (len(cameras), N) bool "
        "array, or with packed=True the (len(cameras), ceil(N / 8)) uint8 bits (point i is bit i % 8 of byte "
        "i // 8: numpy.unpackbits(bits, axis=1, bitorder=\"little\")[:, :N]). Equal to visible(points, camera, "
        "normals, estimate_normals=False) on the file's points: normals are the file's, never estimated (without "
        "them back-point removal is skipped). point_spacing: surface mode's spacing (0 = estimated from a "
        "sample of the file, as estimate_point_spacing). The GIL is released while it runs.");
  m.def("estimate_point_spacing", &estimate_point_spacing, py::arg("points"), py::arg("samples") = 2048,
        py::arg("seed") = 1,
        "Median distance from a point to its nearest neighbour over up to `samples` points chosen with "
        "`seed`: what visible(mode=\"surface\") estimates when point_spacing=0. 0.0 for fewer than 2 points.");
  m.def("spatial_order", &spatial_order, py::arg("points"),
        "A permutation (uint32 array of length N) that puts points close in space close in memory: 3D "
        "Morton order on a 2^21 grid over the bounding box, ties by index; order[j] is the original index "
        "of the j-th point. visible(points[order], ...) then runs faster (the mask comes in the new order).");
  m.def("render", &render, py::arg("points"), py::arg("camera"), py::arg("normals") = py::none(),
        py::arg("colors") = py::none(), py::arg("gaps") = "fill", py::arg("splat") = 0, py::arg("shading") = true,
        py::arg("background") = std::array<int, 3>{255, 255, 255}, py::arg("estimate_normals") = true,
        py::arg("color_by") = py::none(), py::arg("legend") = "",
        "Image (H x W x 3 uint8) of the points the camera sees (pixel mode), as `pointvis render` draws it. "
        "gaps: \"fill\" (inserted points where the window filter hid one), \"hide\" or \"mark\" (hidden "
        "points in pink). splat: pixels across each point; 0 chooses it from the point spacing on screen so "
        "the surface looks closed (screen_scale_for). normals=None: as in visible(), and estimated normals "
        "also shade the points. colors: uint8, or floats in [0, 1] (Open3D's) scaled by 255. color_by: one "
        "value per point instead of colours: bools (a mask: visible orange, hidden grey) or numbers "
        "(viridis over their range), with a legend strip along the bottom titled `legend`. points: an "
        "N x 3 array, the dict read() returns, or any object with a `points` attribute (an Open3D "
        "PointCloud: its normals and colors are used too unless given).");
  m.def("preview", &preview, py::arg("points"), py::arg("camera"), py::arg("mask"), py::arg("normals") = py::none(),
        py::arg("colors") = py::none(), py::arg("splat") = 0, py::arg("shading") = true,
        "What `pointvis visible --preview` draws (render_mask_preview): every point through a depth test, those "
        "`mask` (one bool per point, e.g. visible()'s result) sets in their own colour (orange without "
        "colours), the others grey, with a legend counting both. Grey pixels are hidden points a plain depth "
        "buffer would show. H x W x 3 uint8; splat 0: from the point spacing.");
  m.def("write_image", &write_image, py::arg("path"), py::arg("image"),
        "Writes an H x W x 3 uint8 array as .png, or .jpg / .jpeg (quality 95), by extension, atomically "
        "(any other extension is an error, so an image is never saved under a wrong name).");
  m.def("sample", &sample, py::arg("mesh"), py::arg("n") = 100000, py::arg("seed") = 1, py::arg("normals") = "face",
        "n points spread uniformly over the area of the mesh file `mesh` (.ply, .obj), as `pointvis sample` "
        "does; the same seed gives the same points on every platform. normals: \"face\" (the triangle's) or "
        "\"interpolated\" (blended vertex normals). Returns a dict like read(): positions, normals (N x 3 "
        "float32), colors (N x 3 uint8, interpolated, or None).");
  m.def("estimate_normals", &estimate_normals, py::arg("points"), py::arg("k") = 16, py::arg("sensor") = py::none(),
        py::arg("radius") = 0.0, py::arg("threads") = 0,
        "PCA normals over the k nearest neighbours (N x 3 float32). sensor=(x, y, z): normals face it; "
        "otherwise consistently oriented outward.");

  m.def("read_colmap", &read_colmap, py::arg("dir"),
        "Cameras of a COLMAP text model (read_colmap_text: DIR/cameras.txt and DIR/images.txt, or DIR/sparse/0, "
        "DIR/0, DIR/sparse). Returns a list, in images.txt order, of dicts: name, image_id, camera_id, model, "
        "camera (pointvis.Camera).");
  // colorize and colorize_colmap take the same cloud and colouring keywords, between their sources
  // and their own keywords.
  std::apply(
      [&](const auto&... cloud_and_colouring) {
        m.def("colorize", &colorize, py::arg("points"), py::arg("cameras"), py::arg("images"), cloud_and_colouring...,
              py::arg("threads") = 0,
              "Colours the points from photos: cameras[i] (pointvis.Camera) took images[i] (H x W x 3 uint8, the "
              "camera's size). Each point takes the weighted mean (linear light) of the photos whose camera sees it "
              "(surface-mode visibility), skipping occlusion edges (margin pixels) and the image border (border "
              "pixels). normals: used as given (back points removed); None with estimate_normals: estimated for "
              "the weight only. colors: the cloud's own, kept by unseen points unless flag_unseen. Returns a dict: "
              "colors (N x 3 uint8), views (N uint16), coloured (N bool), coloured_count, per_view, warnings.");
        m.def("colorize_colmap", &colorize_colmap, py::arg("points"), py::arg("colmap_dir"), py::arg("images_dir"),
              cloud_and_colouring..., py::arg("skip_missing") = false, py::arg("threads") = 0,
              py::arg("allow_outside_folder") = false,
              "colorize() with the cameras of a COLMAP text model and the photos images_dir/NAME, read one at a "
              "time, as `pointvis colorize` does (a missing photo is an error unless skip_missing; a photo of "
              "another size than its camera is an error; an image name leading outside images_dir is refused "
              "unless allow_outside_folder). Same dict; per_view also has name, image_id, skipped.");
      },
      colorize_keywords());
  m.def("write", &write_cloud, py::arg("path"), py::arg("points"), py::arg("normals") = py::none(),
        py::arg("colors") = py::none(), py::arg("origin") = py::none(),
        "Writes a point cloud by extension (write_point_cloud: .ply binary, .xyz/.txt text), atomically "
        "(a temporary file beside the target, then renamed).");
}
