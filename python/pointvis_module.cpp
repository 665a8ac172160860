// The Python module `pointvis`: a thin shell over the library (STYLE.md habit 1), with the C++
// names unchanged. Arrays cross without copies where numpy already holds what the library wants
// (C-contiguous float32 N x 3 positions / normals, uint8 N x 3 colours); anything else is
// converted once (forcecast) and the copy lives only for the call. pointvis::Error becomes
// ValueError (bad_input, bad_argument) or OSError (write_failed) with the library's message.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "pointvis/camera.h"
#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/normals.h"
#include "pointvis/point_cloud.h"
#include "pointvis/render.h"
#include "pointvis/visibility.h"

#ifndef POINTVIS_VERSION
#define POINTVIS_VERSION "unknown"
#endif

namespace py = pybind11;

namespace {

using pointvis::Rgb8;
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

// A vector handed to numpy without a copy: the capsule owns it.
template <class T>
py::array rows3_to_numpy(std::vector<T>&& rows, py::dtype dtype, std::size_t item_bytes) {
  auto* owned = new std::vector<T>(std::move(rows));
  py::capsule free_when_done(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  const auto n = static_cast<py::ssize_t>(owned->size());
  const auto item = static_cast<py::ssize_t>(item_bytes);
  return py::array(dtype, {n, py::ssize_t{3}}, {3 * item, item}, owned->data(), free_when_done);
}

pointvis::Camera camera_from_keys(const py::kwargs& keys) {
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

// The normals the visibility call gets, as the CLI's normals_for_visibility (cli/common.cpp)
// chooses them: the caller's when given; else, with `estimate`, estimate_normals with its defaults
// (16 nearest neighbours, consistently outward), so that back-point removal (paper 2.4) runs; else
// none, and that stage is skipped. Called without the GIL; `storage` owns estimated normals.
std::span<const Vec3f> normals_for_visibility(std::span<const Vec3f> positions, std::span<const Vec3f> given,
                                              bool given_none, bool estimate, std::vector<Vec3f>& storage) {
  if (!given_none || !estimate || positions.empty()) return given;
  storage = pointvis::estimate_normals(positions).normals;
  return storage;
}

pointvis::VisibilitySettings visible_settings(const std::string& mode, double k, int threads, double point_spacing) {
  if (threads < 0) throw py::value_error("threads: expected 0 (all cores) or a positive count, got " + std::to_string(threads));
  if (!(point_spacing >= 0) || !std::isfinite(point_spacing))
    throw py::value_error("point_spacing: expected 0 (estimate) or a positive number, got " + std::to_string(point_spacing));
  pointvis::VisibilitySettings settings;
  settings.point_spacing = point_spacing;
  settings.mode = mode_from_name(mode);
  settings.window.k = k;
  settings.threads = threads;
  return settings;
}

// Per Python thread (the GIL is released, so calls from several threads run at once): the
// fast path's working memory, kept from call to call so that a view allocates nothing and never
// clears a whole image. It holds about 13 bytes per pixel of the largest image and 8 bytes per
// point of the largest cloud this thread has seen.
pointvis::VisibilityScratch& thread_scratch() {
  thread_local pointvis::VisibilityScratch scratch;
  return scratch;
}

// The fast path: compute_visible_mask writes straight into the numpy array (bool is one byte
// holding 0 or 1, the library's mask values). Same mask as compute_visibility, entry by entry.
py::array_t<bool> visible(const py::object& points, const pointvis::Camera& camera, const py::object& normals,
                          const std::string& mode, double k, bool estimate_normals, int threads, double point_spacing) {
  static_assert(sizeof(bool) == sizeof(std::uint8_t));
  const Rows3<float> p = as_rows3<float>(points, "points");
  const Rows3<float> n = optional_rows3<float>(normals, "normals", p.rows);
  const pointvis::VisibilitySettings settings = visible_settings(mode, k, threads, point_spacing);
  const std::span<const Vec3f> positions = as_vec3f(p), given = as_vec3f(n);
  const bool given_none = normals.is_none();
  py::array_t<bool> out(static_cast<py::ssize_t>(p.rows));
  const std::span<std::uint8_t> mask(reinterpret_cast<std::uint8_t*>(out.mutable_data()), p.rows);
  {
    py::gil_scoped_release unlocked;
    std::vector<Vec3f> estimated;
    const pointvis::PointsView view{positions,
                                    normals_for_visibility(positions, given, given_none, estimate_normals, estimated),
                                    {}};
    pointvis::compute_visible_mask(camera, view, settings, mask, thread_scratch());
  }
  return out;
}

// The reference path, compute_visibility (all its per-stage outputs, then the mask), which
// visible() used before the fast path: kept, private, for the tests that compare the two.
py::array_t<bool> visible_reference(const py::object& points, const pointvis::Camera& camera, const py::object& normals,
                                    const std::string& mode, double k, bool estimate_normals, double point_spacing) {
  const Rows3<float> p = as_rows3<float>(points, "points");
  const Rows3<float> n = optional_rows3<float>(normals, "normals", p.rows);
  const pointvis::VisibilitySettings settings = visible_settings(mode, k, 1, point_spacing);
  const std::span<const Vec3f> positions = as_vec3f(p), given = as_vec3f(n);
  const bool given_none = normals.is_none();
  pointvis::VisibilityResult result;
  {
    py::gil_scoped_release unlocked;
    std::vector<Vec3f> estimated;
    const pointvis::PointsView view{positions,
                                    normals_for_visibility(positions, given, given_none, estimate_normals, estimated),
                                    {}};
    result = pointvis::compute_visibility(camera, view, settings);
  }
  py::array_t<bool> out(static_cast<py::ssize_t>(p.rows));
  bool* dst = out.mutable_data();
  for (std::size_t i = 0; i < p.rows; ++i) dst[i] = result.visible[i] != 0;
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
  std::vector<std::uint32_t> order;
  {
    py::gil_scoped_release unlocked;
    order = pointvis::spatial_order(as_vec3f(p));
  }
  if (order.empty()) return py::array_t<std::uint32_t>(0);
  auto* owned = new std::vector<std::uint32_t>(std::move(order));
  py::capsule free_when_done(owned, [](void* q) { delete static_cast<std::vector<std::uint32_t>*>(q); });
  return py::array_t<std::uint32_t>(static_cast<py::ssize_t>(owned->size()), owned->data(), free_when_done);
}

// Draws what the camera sees, as the CLI's render command does: pixel-mode visibility, then the
// visible points, then (fill) the inserted points, then (mark) the window-hidden points in pink.
// Estimated normals (normals_for_visibility) also shade the points, as in the CLI.
py::array_t<std::uint8_t> render(const py::object& points, const pointvis::Camera& camera, const py::object& normals,
                                 const py::object& colors, const std::string& gaps, int splat, bool shading,
                                 std::array<int, 3> background, bool estimate_normals) {
  const Rows3<float> p = as_rows3<float>(points, "points");
  const Rows3<float> n = optional_rows3<float>(normals, "normals", p.rows);
  const Rows3<std::uint8_t> c = optional_rows3<std::uint8_t>(colors, "colors", p.rows);
  for (int v : background)
    if (v < 0 || v > 255) throw py::value_error("background: expected three integers in [0, 255], got " + std::to_string(v));
  pointvis::VisibilitySettings settings;
  settings.mode = pointvis::VisibilityMode::pixel;
  settings.gaps = gaps_from_name(gaps);
  pointvis::RenderSettings look;
  look.splat_size = splat;
  look.shading = shading;
  look.background = {static_cast<std::uint8_t>(background[0]), static_cast<std::uint8_t>(background[1]),
                     static_cast<std::uint8_t>(background[2])};
  const std::span<const Vec3f> positions = as_vec3f(p), given = as_vec3f(n);
  const std::span<const Rgb8> rgb = as_rgb8(c);
  const bool given_none = normals.is_none();
  pointvis::Framebuffer frame;
  {
    py::gil_scoped_release unlocked;
    std::vector<Vec3f> estimated;
    const pointvis::PointsView view{positions,
                                    normals_for_visibility(positions, given, given_none, estimate_normals, estimated),
                                    rgb};
    const pointvis::VisibilityResult result = pointvis::compute_visibility(camera, view, settings);
    frame = pointvis::make_framebuffer(camera, look.background);
    pointvis::draw_points(frame, camera, view, result.visible, look);
    if (settings.gaps == pointvis::GapMode::fill && !result.inserted.positions.empty())
      pointvis::draw_points(frame, camera, result.inserted.view(), {}, look);
    if (settings.gaps == pointvis::GapMode::mark && !result.window_hidden.empty())
      pointvis::draw_points(frame, camera, view, result.window_hidden, look, result.window_hidden);
  }
  const pointvis::Image& image = frame.color;
  py::array_t<std::uint8_t> out({static_cast<py::ssize_t>(image.height), static_cast<py::ssize_t>(image.width),
                                 py::ssize_t{3}});
  std::memcpy(out.mutable_data(), image.rgb.data(), image.rgb.size());
  return out;
}

py::dict read_cloud(const std::string& path) {
  pointvis::PointCloud cloud;
  {
    py::gil_scoped_release unlocked;
    cloud = pointvis::read_point_cloud(path);
  }
  py::dict out;
  const bool has_normals = cloud.has_normals(), has_colors = cloud.has_colors();
  out["positions"] = rows3_to_numpy(std::move(cloud.positions), py::dtype::of<float>(), sizeof(float));
  out["normals"] = has_normals ? py::object(rows3_to_numpy(std::move(cloud.normals), py::dtype::of<float>(), sizeof(float)))
                               : py::object(py::none());
  out["colors"] = has_colors ? py::object(rows3_to_numpy(std::move(cloud.colors), py::dtype::of<std::uint8_t>(), 1))
                             : py::object(py::none());
  return out;
}

py::array estimate_normals(const py::object& points, int k, const py::object& sensor, double radius, int threads) {
  const Rows3<float> p = as_rows3<float>(points, "points");
  pointvis::NormalSettings settings;
  settings.k = k;
  settings.radius = radius;
  settings.threads = threads;
  if (!sensor.is_none()) {
    const auto xyz = sensor.cast<std::array<double, 3>>();
    settings.orientation = pointvis::NormalOrientation::toward_viewpoint;
    settings.viewpoint = {xyz[0], xyz[1], xyz[2]};
  }
  pointvis::NormalEstimate estimate;
  {
    py::gil_scoped_release unlocked;
    estimate = pointvis::estimate_normals(as_vec3f(p), settings);
  }
  return rows3_to_numpy(std::move(estimate.normals), py::dtype::of<float>(), sizeof(float));
}

}  // namespace

PYBIND11_MODULE(pointvis, m) {
  m.doc() = "Which points of a point cloud a camera sees, and pictures of what it sees (pointvis).";
  m.attr("__version__") = POINTVIS_VERSION;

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
      .def_static("from_json", &pointvis::read_camera_json, py::arg("path"), "Reads a camera JSON file.")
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
        "Reads a point cloud (PLY, OBJ, XYZ text, ... by extension). Returns a dict: positions (N x 3 "
        "float32), normals (N x 3 float32 or None), colors (N x 3 uint8 or None).");
  m.def("visible", &visible, py::arg("points"), py::arg("camera"), py::arg("normals") = py::none(),
        py::arg("mode") = "surface", py::arg("k") = 20.0, py::arg("estimate_normals") = true, py::arg("threads") = 0,
        py::arg("point_spacing") = 0.0,
        "Per point, whether the camera sees it (bool array of length N). mode: \"surface\" (every point "
        "on the visible surface) or \"pixel\" (the paper's rule, at most one point per pixel). k: the "
        "window filter's depth-jump factor. normals=None with estimate_normals=True: normals are "
        "estimated as estimate_normals(points) does, so back points are removed; estimate_normals=False: "
        "back-point removal is skipped. threads: worker threads (0 = all cores, 1 = the calling thread); "
        "the mask is the same for any count. point_spacing: surface mode's median nearest-neighbour spacing "
        "(0 = estimate_point_spacing(points) on every call; pass it for many views of one cloud). Runs "
        "the library's fast path (compute_visible_mask), whose mask equals compute_visibility's entry by entry. C-contiguous float32 N x 3 arrays are used "
        "without a copy; other dtypes or layouts are converted. The GIL is released while it runs.");
  m.def("_visible_reference", &visible_reference, py::arg("points"), py::arg("camera"), py::arg("normals") = py::none(),
        py::arg("mode") = "surface", py::arg("k") = 20.0, py::arg("estimate_normals") = true,
        py::arg("point_spacing") = 0.0,
        "visible() through compute_visibility, single-threaded (the path visible() took before the fast "
        "path); for tests. Same arguments and result as visible().");
  m.def("estimate_point_spacing", &estimate_point_spacing, py::arg("points"), py::arg("samples") = 2048,
        py::arg("seed") = 1,
        "Median distance from a point to its nearest neighbour over up to `samples` points chosen with "
        "`seed`: what visible(mode=\"surface\") estimates when point_spacing=0. 0.0 for fewer than 2 points.");
  m.def("spatial_order", &spatial_order, py::arg("points"),
        "A permutation (uint32 array of length N) that puts points close in space close in memory: 3D "
        "Morton order on a 2^21 grid over the bounding box, ties by index; order[j] is the original index "
        "of the j-th point. visible(points[order], ...) then runs faster (the mask comes in the new order).");
  m.def("render", &render, py::arg("points"), py::arg("camera"), py::arg("normals") = py::none(),
        py::arg("colors") = py::none(), py::arg("gaps") = "fill", py::arg("splat") = 1, py::arg("shading") = true,
        py::arg("background") = std::array<int, 3>{255, 255, 255}, py::arg("estimate_normals") = true,
        "Image (H x W x 3 uint8) of the points the camera sees (pixel mode). gaps: \"fill\" (inserted "
        "points where the window filter hid one), \"hide\" or \"mark\" (hidden points in pink). "
        "normals=None: as in visible(), and estimated normals also shade the points.");
  m.def("estimate_normals", &estimate_normals, py::arg("points"), py::arg("k") = 16, py::arg("sensor") = py::none(),
        py::arg("radius") = 0.0, py::arg("threads") = 0,
        "PCA normals over the k nearest neighbours (N x 3 float32). sensor=(x, y, z): normals face it; "
        "otherwise consistently oriented outward.");
}
