// Pictures of many views whose surfaces look closed (color_map.h, render_closed_views): the splat
// and the visibility resolution from the point spacing on screen, per view.
#include "pointvis/color_map.h"

namespace pointvis {

VisibleMasksResult render_closed_views(const PointsView& points, std::span<const Camera> cameras,
                                       const VisibleMasksSettings& settings, const RenderSettings& render,
                                       const RenderedViewCallback& on_image, std::vector<ScreenScale>* scales) {
  std::vector<ScreenScale> chosen(cameras.size(), ScreenScale{0, 1, render.splat_size});
  if (render.splat_size != 0) {
    if (scales) *scales = chosen;
    return render_views(points, cameras, settings, render, on_image);
  }
  // The spacing is a property of the cloud: estimated once for every view.
  const double spacing = points.positions.empty() ? 0 : estimate_point_spacing(points.positions);
  std::vector<Camera> visibility_cameras(cameras.begin(), cameras.end());
  for (std::size_t k = 0; k < cameras.size(); ++k) {
    chosen[k] = screen_scale_for(cameras[k], points.positions, spacing);
    visibility_cameras[k] = scaled_down_camera(cameras[k], chosen[k].pixel_scale);
  }
  if (scales) *scales = chosen;
  VisibleMasksSettings s = settings;
  s.full_results = true;
  return compute_visible_masks(points, visibility_cameras, s, [&](const VisibleView& v) {
    RenderSettings r = render;
    r.splat_size = chosen[v.index].splat_size;
    // The splats close an evenly sampled surface; the gaps of an uneven one close in the picture.
    // Not with --gaps hide, whose holes are what the user asked to see.
    if (s.visibility.gaps != GapMode::hide) r.hole_radius = hole_radius_for_splat(r.splat_size);
    const Image image = render_visibility(cameras[v.index], v.points, *v.full, s.visibility.gaps, r);
    if (on_image) on_image(v.index, image, v.stats);
  });
}

}  // namespace pointvis
