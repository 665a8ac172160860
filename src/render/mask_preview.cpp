// A visibility mask drawn over the view it was computed for (color_map.h, render_mask_preview).
#include <algorithm>
#include <string>

#include "pointvis/color_map.h"
#include "pointvis/error.h"

namespace pointvis {

Image render_mask_preview(const Camera& camera, const PointsView& points, std::span<const std::uint8_t> visible,
                          const RenderSettings& settings) {
  if (visible.size() != points.size())
    throw_bad_argument("render_mask_preview: a mask of " + std::to_string(visible.size()) + " entries for " +
                       std::to_string(points.size()) + " points; expected one per point");
  std::vector<Rgb8> colors(points.size());
  std::size_t seen = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (visible[i]) ++seen;
    colors[i] = !visible[i] ? kHiddenColor : points.has_colors() ? points.colors[i] : kVisibleColor;
  }
  PointsView coloured = points;
  coloured.colors = colors;
  RenderSettings s = settings;
  s.depth_test = true;
  if (s.splat_size == 0) s.splat_size = screen_scale_for(camera, points.positions).splat_size;
  Image image = render_points(camera, coloured, {}, s);
  ColorLegend legend;
  legend.swatches = {{points.has_colors() ? Rgb8{60, 60, 60} : kVisibleColor, "visible " + std::to_string(seen)},
                     {kHiddenColor, "hidden " + std::to_string(points.size() - seen)}};
  if (points.has_colors()) legend.swatches[0].second = "visible (own colours) " + std::to_string(seen);
  draw_legend(image, legend);
  return image;
}

}  // namespace pointvis
