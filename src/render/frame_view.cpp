// A camera that shows a whole cloud, from a chosen eye or the default side view (render.h,
// frame_view): what Python's Camera.framing and the default pictures use.
#include <cmath>

#include "pointvis/error.h"
#include "pointvis/color_map.h"

namespace pointvis {

Camera frame_view(const Bounds& box, const Vec3d* eye, int width, int height, double fov_y_deg, Vec3d up) {
  if (!is_finite(box.min) || !is_finite(box.max) || box.min.x > box.max.x || box.min.y > box.max.y ||
      box.min.z > box.max.z)
    throw_bad_argument("frame_view: an empty or non-finite bounding box (no usable points to frame)");
  if (!eye) return frame_bounds(box.min, box.max, width, height, fov_y_deg, default_view_from(box), up);
  const Vec3d centre = (to_double(box.min) + to_double(box.max)) * 0.5;
  const Vec3d from = *eye - centre;
  if (!(length(from) > 0)) throw_bad_argument("frame_view: the eye is at the centre of the cloud; it must look at it from outside");
  // frame_bounds puts the eye exactly where the bounding sphere fits; keep the given eye when it is
  // farther out than that.
  const Camera fitted = frame_bounds(box.min, box.max, width, height, fov_y_deg, from, up);
  if (length(eye_position(fitted) - centre) >= length(from)) return fitted;
  LookAt la;
  la.eye = *eye;
  la.target = centre;
  la.up = length(cross(normalize(up), normalize(from))) < 1e-3 ? (std::abs(normalize(from).z) < 0.9 ? Vec3d{0, 0, 1} : Vec3d{0, 1, 0}) : up;
  la.fov_y_deg = fov_y_deg;
  la.width = width;
  la.height = height;
  return make_look_at_camera(la);
}

}  // namespace pointvis
