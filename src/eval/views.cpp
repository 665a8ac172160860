// The fixed view set of `pointvis eval`: a Fibonacci sphere of framing views and close-ups.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/eval.h"

namespace pointvis {
namespace {

// pi (3 - sqrt 5): consecutive directions turn by the golden angle, so no two line up.
const double kGoldenAngle = std::numbers::pi * (3.0 - std::sqrt(5.0));

void check_views(const Bounds& box, int count, const char* what) {
  if (count < 0) throw_bad_argument(std::string(what) + ": count = " + std::to_string(count) + "; expected >= 0");
  if (!is_finite(box.min) || !is_finite(box.max) || box.min.x > box.max.x || box.min.y > box.max.y ||
      box.min.z > box.max.z)
    throw_bad_argument(std::string(what) + ": the bounding box is empty or not finite");
}

Vec3d fibonacci_direction(int i, int count, double phase) {
  const double y = 1.0 - (2.0 * i + 1.0) / count;
  const double r = std::sqrt(std::max(0.0, 1.0 - y * y));
  const double phi = (i + phase) * kGoldenAngle;
  return {r * std::cos(phi), y, r * std::sin(phi)};
}

}  // namespace

std::vector<Camera> sphere_views(const Bounds& box, int count, int width, int height, double fov_y_deg) {
  check_views(box, count, "sphere_views");
  std::vector<Camera> views;
  for (int i = 0; i < count; ++i)
    views.push_back(frame_bounds(box.min, box.max, width, height, fov_y_deg, fibonacci_direction(i, count, 0)));
  return views;
}

std::vector<Camera> close_up_views(const Bounds& box, int count, int width, int height, double fov_y_deg,
                                   double distance_fraction) {
  check_views(box, count, "close_up_views");
  if (!(std::isfinite(distance_fraction) && distance_fraction > 0))
    throw_bad_argument("close_up_views: distance_fraction = " + std::to_string(distance_fraction) +
                       "; expected a finite number > 0");
  const Vec3d center = (to_double(box.min) + to_double(box.max)) * 0.5;
  const Vec3d half = (to_double(box.max) - to_double(box.min)) * 0.5;
  std::vector<Camera> views;
  for (int i = 0; i < count; ++i) {
    const Vec3d dir = fibonacci_direction(i, count, 0.5);
    // frame_bounds' distance for this view, from the camera it builds: the eye to the centre.
    const Camera framing = frame_bounds(box.min, box.max, width, height, fov_y_deg, dir);
    const double framing_distance = length(eye_position(framing) - center);
    // Leaving the box along dir: the first face reached, min over axes of half / |dir|.
    double to_surface = std::numeric_limits<double>::infinity();
    for (auto [h, d] : {std::pair{half.x, dir.x}, {half.y, dir.y}, {half.z, dir.z}})
      if (std::abs(d) > 0) to_surface = std::min(to_surface, h / std::abs(d));
    LookAt look_at;
    look_at.eye = center + dir * std::max(distance_fraction * framing_distance, 1.05 * to_surface);
    look_at.target = center;
    look_at.up = {0, 1, 0};
    // As frame_bounds does: an up parallel to the view would be rejected.
    if (length(cross(look_at.up, dir)) < 1e-3) look_at.up = {0, 0, 1};
    look_at.fov_y_deg = fov_y_deg;
    look_at.width = width;
    look_at.height = height;
    views.push_back(make_look_at_camera(look_at));
  }
  return views;
}

}  // namespace pointvis
