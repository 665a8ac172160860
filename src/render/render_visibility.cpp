// Drawing a visibility result (render.h, render_visibility): the pictures of the paper's figures.
#include "pointvis/error.h"
#include "pointvis/render.h"

namespace pointvis {

Image render_visibility(const Camera& world_camera, const PointsView& world_points, const VisibilityResult& result,
                        GapMode gaps, const RenderSettings& settings) {
  // A camera in world coordinates meets positions relative to the cloud's origin here, once.
  const LocalFrame local = in_local_frame(world_camera, world_points);
  const Camera& camera = local.camera;
  const PointsView& points = local.points;
  if (result.visible.size() != points.size() ||
      (!result.window_hidden.empty() && result.window_hidden.size() != points.size()))
    throw_bad_argument("render_visibility: a result for " + std::to_string(result.visible.size()) + " points; the cloud has " +
                       std::to_string(points.size()));
  Framebuffer frame = make_framebuffer(camera, settings.background);
  draw_points(frame, camera, points, result.visible, settings);
  if (gaps == GapMode::fill && !result.inserted.positions.empty())
    draw_points(frame, camera, result.inserted.view(), {}, settings);
  // Window-hidden points won their pixels in the depth buffer, so drawing them last with the depth
  // test shows them exactly where the filter removed them (paper Figure 6).
  if (gaps == GapMode::mark && !result.window_hidden.empty())
    draw_points(frame, camera, points, result.window_hidden, settings, result.window_hidden);
  close_holes(frame, settings.hole_radius);
  return std::move(frame.color);
}

}  // namespace pointvis
