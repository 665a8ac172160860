// Pinhole camera maths; conventions are documented once, in include/pointvis/camera.h.
#include "pointvis/camera.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "pointvis/error.h"
#include "core/projection.h"

namespace pointvis {
namespace {

const double* rotation_row(const Camera& c, int r) { return &c.world_to_camera[static_cast<std::size_t>(4 * r)]; }

void check_size(int width, int height) {
  if (width < 1 || height < 1 || width > kMaxImageSide || height > kMaxImageSide)
    throw_bad_argument("image size " + std::to_string(width) + "x" + std::to_string(height) +
                       " is out of range; expected width and height in [1, " + std::to_string(kMaxImageSide) + "]");
  if (static_cast<long long>(width) * height > kMaxImagePixels)
    throw_bad_argument("image size " + std::to_string(width) + "x" + std::to_string(height) +
                       " has more than " + std::to_string(kMaxImagePixels) + " pixels");
}

std::string fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace

void validate_camera(const Camera& c) {
  check_size(c.width, c.height);
  if (!(std::isfinite(c.fx) && c.fx > 0) || !(std::isfinite(c.fy) && c.fy > 0))
    throw_bad_argument("focal lengths fx=" + fmt(c.fx) + ", fy=" + fmt(c.fy) + " must be finite and positive");
  if (!std::isfinite(c.cx) || !std::isfinite(c.cy))
    throw_bad_argument("principal point cx=" + fmt(c.cx) + ", cy=" + fmt(c.cy) + " must be finite");
  for (double v : c.world_to_camera)
    if (!std::isfinite(v)) throw_bad_argument("world_to_camera holds a NaN or infinite entry");
  for (std::size_t k : {3, 7, 11})
    if (std::abs(c.world_to_camera[k]) > kMaxCoordinate)
      throw_bad_argument("world_to_camera translation " + fmt(c.world_to_camera[k]) + " is too far out; expected at most " +
                         fmt(kMaxCoordinate) + " in magnitude");
  const auto& m = c.world_to_camera;
  if (m[12] != 0 || m[13] != 0 || m[14] != 0 || m[15] != 1)
    throw_bad_argument("world_to_camera last row is [" + fmt(m[12]) + " " + fmt(m[13]) + " " + fmt(m[14]) + " " +
                       fmt(m[15]) + "]; expected [0 0 0 1]");
  // R R^T = I and det R = +1: anything else is a scale, shear or mirror, which the projection
  // and the back-point test (via the eye position) would silently get wrong.
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double* a = rotation_row(c, i);
      const double* b = rotation_row(c, j);
      double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
      if (std::abs(d - (i == j ? 1.0 : 0.0)) > 1e-4)
        throw_bad_argument("world_to_camera rotation block is not orthonormal (row " + std::to_string(i) + " . row " +
                           std::to_string(j) + " = " + fmt(d) + ")");
    }
  const double* r0 = rotation_row(c, 0);
  const double* r1 = rotation_row(c, 1);
  const double* r2 = rotation_row(c, 2);
  double det = r0[0] * (r1[1] * r2[2] - r1[2] * r2[1]) - r0[1] * (r1[0] * r2[2] - r1[2] * r2[0]) +
               r0[2] * (r1[0] * r2[1] - r1[1] * r2[0]);
  if (det < 0) throw_bad_argument("world_to_camera rotation block is a reflection (determinant -1); expected a rotation");
  const Distortion& d = c.distortion;
  for (double k : {d.k1, d.k2, d.k3, d.p1, d.p2})
    if (!std::isfinite(k)) throw_bad_argument("a distortion coefficient is NaN or infinite");
  if (c.projection == Projection::orthographic && d.any())
    throw_bad_argument("lens distortion is only supported for perspective cameras");
}

double orthonormalize_rotation(std::array<double, 16>& m) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = m[static_cast<std::size_t>(4 * i + j)];
  if (!r.allFinite()) throw_bad_argument("the rotation block holds a NaN or infinite entry");
  const double deviation = (r * r.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(deviation <= kRotationRepairTolerance))
    throw_bad_argument("the rotation block is not a rotation: its rows are off orthonormal by " + fmt(deviation) +
                       " (largest |R R^T - I| entry; at most " + fmt(kRotationRepairTolerance) +
                       " is taken as rounding); expected a rotation without scale or shear");
  if (r.determinant() < 0)
    throw_bad_argument("the rotation block is a reflection (determinant " + fmt(r.determinant()) + "); expected a rotation");
  if (deviation == 0) return 0;
  // The orthogonal factor of the polar decomposition, U V^T: the rotation nearest to r in the
  // Frobenius norm. Its determinant is +1 here, since r is close to a rotation.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d nearest = svd.matrixU() * svd.matrixV().transpose();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m[static_cast<std::size_t>(4 * i + j)] = nearest(i, j);
  return deviation;
}

std::array<double, 16> world_to_camera_in_opencv_axes(const std::array<double, 16>& w2c, AxisConvention convention) {
  std::array<double, 16> out = w2c;
  // OpenCV's camera axes are OpenGL's with y and z negated: negate those rows of [R t].
  if (convention == AxisConvention::opengl)
    for (std::size_t k = 4; k < 12; ++k) out[k] = -out[k];
  return out;
}

std::array<double, 16> world_to_camera_from_camera_to_world(const std::array<double, 16>& c2w,
                                                           AxisConvention convention) {
  // [R t]^-1 = [R^T, -R^T t] for a rotation R.
  std::array<double, 16> out{};
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = 0; j < 3; ++j) out[4 * i + j] = c2w[4 * j + i];
    out[4 * i + 3] = -(c2w[i] * c2w[3] + c2w[4 + i] * c2w[7] + c2w[8 + i] * c2w[11]);
  }
  out[15] = 1;
  return world_to_camera_in_opencv_axes(out, convention);
}

Camera camera_relative_to(const Camera& camera, Vec3d origin) {
  // p_cam = R (origin + local) + t = R local + (R origin + t).
  Camera out = camera;
  auto& m = out.world_to_camera;
  for (std::size_t r = 0; r < 3; ++r)
    m[4 * r + 3] += m[4 * r] * origin.x + m[4 * r + 1] * origin.y + m[4 * r + 2] * origin.z;
  return out;
}

Camera make_pinhole_camera(int width, int height, double fx, double fy, double cx, double cy,
                           const std::array<double, 16>& world_to_camera) {
  const Camera c{.width = width, .height = height, .fx = fx, .fy = fy, .cx = cx, .cy = cy,
                 .world_to_camera = world_to_camera, .projection = Projection::perspective, .distortion = {}};
  validate_camera(c);
  return c;
}

Camera make_look_at_camera(const LookAt& la) {
  check_size(la.width, la.height);
  if (!is_finite(la.eye) || !is_finite(la.target) || !is_finite(la.up) || !std::isfinite(la.fov_y_deg))
    throw_bad_argument("look-at camera has a NaN or infinite eye, target, up or fov_y_deg");
  for (const auto& [what, v] : {std::pair<const char*, Vec3d>{"eye", la.eye}, {"target", la.target}})
    if (std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)}) > kMaxCoordinate)
      throw_bad_argument(std::string("look-at camera's ") + what + " (" + fmt(v.x) + ", " + fmt(v.y) + ", " + fmt(v.z) +
                         ") is too far out; expected coordinates of at most " + fmt(kMaxCoordinate) + " in magnitude");
  if (!(la.fov_y_deg > 0 && la.fov_y_deg < 180))
    throw_bad_argument("fov_y_deg = " + fmt(la.fov_y_deg) + " is out of range; expected degrees in (0, 180)");
  // Directions are normalised after scaling by their largest component, so that neither a tiny
  // nor a huge vector over- or underflows on the way (length() squares the components).
  const auto unit = [](Vec3d v) {
    const double largest = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
    return largest > 0 ? normalize(v * (1.0 / largest)) : Vec3d{};
  };
  const Vec3d forward = unit(la.target - la.eye);
  if (!(length(forward) > 0)) throw_bad_argument("look-at camera has eye == target; expected distinct points");
  const Vec3d up = unit(la.up);
  if (!(length(up) > 0)) throw_bad_argument("look-at camera has a zero up vector");
  // Rows of R are the camera axes in world coordinates: right, down (OpenCV's +y), forward.
  Vec3d right = cross(forward, up);
  double right_len = length(right);
  if (right_len < 1e-6)
    throw_bad_argument("look-at camera's up vector is parallel to the viewing direction; expected any other up");
  right = right * (1.0 / right_len);
  Vec3d down = cross(forward, right);
  Camera c;
  c.width = la.width;
  c.height = la.height;
  if (la.ortho_height != 0) {
    if (!(std::isfinite(la.ortho_height) && la.ortho_height > 0))
      throw_bad_argument("ortho_height = " + fmt(la.ortho_height) + " must be a positive number of world units");
    c.projection = Projection::orthographic;
    c.fy = la.height / la.ortho_height;
  } else {
    c.fy = 0.5 * la.height / std::tan(la.fov_y_deg * std::numbers::pi / 360.0);
  }
  c.fx = c.fy;
  c.cx = 0.5 * la.width;
  c.cy = 0.5 * la.height;
  const Vec3d rows[3] = {right, down, forward};
  for (int r = 0; r < 3; ++r) {
    auto* m = &c.world_to_camera[static_cast<std::size_t>(4 * r)];
    m[0] = rows[r].x;
    m[1] = rows[r].y;
    m[2] = rows[r].z;
    m[3] = -dot(rows[r], la.eye);
  }
  c.world_to_camera[12] = c.world_to_camera[13] = c.world_to_camera[14] = 0;
  c.world_to_camera[15] = 1;
  return c;
}

Vec3d to_camera(const Camera& c, Vec3d p) {
  const auto& m = c.world_to_camera;
  return {m[0] * p.x + m[1] * p.y + m[2] * p.z + m[3], m[4] * p.x + m[5] * p.y + m[6] * p.z + m[7],
          m[8] * p.x + m[9] * p.y + m[10] * p.z + m[11]};
}

Vec3d to_world(const Camera& c, Vec3d q) {
  const auto& m = c.world_to_camera;
  Vec3d d{q.x - m[3], q.y - m[7], q.z - m[11]};
  // R^T d
  return {m[0] * d.x + m[4] * d.y + m[8] * d.z, m[1] * d.x + m[5] * d.y + m[9] * d.z,
          m[2] * d.x + m[6] * d.y + m[10] * d.z};
}

Vec3d eye_position(const Camera& c) { return to_world(c, {0, 0, 0}); }

Vec3d view_direction(const Camera& c) {
  const auto& m = c.world_to_camera;
  return normalize(Vec3d{m[8], m[9], m[10]});
}

Vec3d direction_to_camera(const Camera& c, Vec3d world) {
  if (c.projection == Projection::orthographic) return view_direction(c) * -1.0;
  return normalize(eye_position(c) - world);
}

TowardsCamera towards_camera(const Camera& c) {
  TowardsCamera t;
  t.orthographic = c.projection == Projection::orthographic;
  t.eye = to_float(eye_position(c));
  t.constant = to_float(view_direction(c) * -1.0);
  return t;
}

namespace detail {

ProjectionMatrix projection_matrix(const Camera& c) {
  const auto& m = c.world_to_camera;
  ProjectionMatrix p{};
  const bool ortho = c.projection == Projection::orthographic;
  p.distorted = c.distortion.any();
  for (std::size_t col = 0; col < 4; ++col) {
    const double r0 = m[col], r1 = m[4 + col], r2 = m[8 + col];
    const double w = ortho ? (col == 3 ? 1.0 : 0.0) : r2;  // the divisor row
    if (p.distorted) {
      p.m[col] = static_cast<float>(r0);
      p.m[4 + col] = static_cast<float>(r1);
    } else {
      p.m[col] = static_cast<float>(c.fx * r0 + c.cx * w);
      p.m[4 + col] = static_cast<float>(c.fy * r1 + c.cy * w);
    }
    p.m[8 + col] = static_cast<float>(w);
    p.m[12 + col] = static_cast<float>(r2);
    if (col < 3) {
      p.r[col] = static_cast<float>(r0);
      p.r[3 + col] = static_cast<float>(r1);
      p.r[6 + col] = static_cast<float>(r2);
    }
  }
  p.fx = static_cast<float>(c.fx);
  p.fy = static_cast<float>(c.fy);
  p.cx = static_cast<float>(c.cx);
  p.cy = static_cast<float>(c.cy);
  p.k1 = static_cast<float>(c.distortion.k1);
  p.k2 = static_cast<float>(c.distortion.k2);
  p.k3 = static_cast<float>(c.distortion.k3);
  p.p1 = static_cast<float>(c.distortion.p1);
  p.p2 = static_cast<float>(c.distortion.p2);
  return p;
}

}  // namespace detail

namespace {

void distort(const Distortion& d, double x, double y, double& xd, double& yd) {
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  xd = x * radial + 2 * d.p1 * x * y + d.p2 * (r2 + 2 * x * x);
  yd = y * radial + d.p1 * (r2 + 2 * y * y) + 2 * d.p2 * x * y;
}

// Inverts distort() by fixed-point iteration, as OpenCV's undistortPoints does; converges for
// the moderate distortion of real lenses within the image.
void undistort(const Distortion& d, double xd, double yd, double& x, double& y) {
  x = xd;
  y = yd;
  for (int it = 0; it < 50; ++it) {
    double px, py;
    distort(d, x, y, px, py);
    const double ex = px - xd, ey = py - yd;
    x -= ex;
    y -= ey;
    if (std::abs(ex) + std::abs(ey) < 1e-14) break;
  }
}

}  // namespace

ImagePoint project(const Camera& c, Vec3d world) {
  Vec3d q = to_camera(c, world);
  ImagePoint ip;
  ip.depth = q.z;
  if (c.projection == Projection::orthographic) {
    ip.u = c.fx * q.x + c.cx;
    ip.v = c.fy * q.y + c.cy;
  } else if (q.z > 0) {
    double x = q.x / q.z, y = q.y / q.z;
    if (c.distortion.any()) distort(c.distortion, x, y, x, y);
    ip.u = c.fx * x + c.cx;
    ip.v = c.fy * y + c.cy;
  }
  return ip;
}

long long pixel_of(const Camera& c, Vec3d world) {
  std::uint32_t pixel = 0;
  float depth = 0;
  if (!detail::project_to_pixel(detail::projection_matrix(c), c.width, c.height, to_float(world), pixel, depth)) return -1;
  return pixel;
}

Vec3d unproject(const Camera& c, double u, double v, double depth) {
  double x = (u - c.cx) / c.fx, y = (v - c.cy) / c.fy;
  if (c.projection == Projection::orthographic) return to_world(c, {x, y, depth});
  if (c.distortion.any()) undistort(c.distortion, x, y, x, y);
  return to_world(c, {x * depth, y * depth, depth});
}

Camera frame_bounds(Vec3f lo, Vec3f hi, int width, int height, double fov_y_deg, Vec3d from, Vec3d up) {
  if (!is_finite(lo) || !is_finite(hi) || lo.x > hi.x || lo.y > hi.y || lo.z > hi.z)
    throw_bad_argument("cannot frame an empty or non-finite bounding box");
  Vec3d center = (to_double(lo) + to_double(hi)) * 0.5;
  double radius = 0.5 * length(to_double(hi) - to_double(lo));
  if (!(radius > 0)) radius = 1;  // a single point: any distance frames it
  double aspect = static_cast<double>(width) / height;
  double half_y = fov_y_deg * std::numbers::pi / 360.0;
  double half_x = std::atan(std::tan(half_y) * aspect);
  double half = std::min(half_y, half_x);
  double dist = radius / std::sin(half);
  Vec3d dir = normalize(from);
  if (!(length(dir) > 0)) throw_bad_argument("frame_bounds: zero viewing direction");
  LookAt la;
  la.eye = center + dir * dist;
  la.target = center;
  la.up = up;
  // An up parallel to the view would be rejected; pick another axis so framing never fails.
  if (length(cross(normalize(up), dir)) < 1e-3) la.up = std::abs(dir.z) < 0.9 ? Vec3d{0, 0, 1} : Vec3d{0, 1, 0};
  la.fov_y_deg = fov_y_deg;
  la.width = width;
  la.height = height;
  return make_look_at_camera(la);
}

}  // namespace pointvis
