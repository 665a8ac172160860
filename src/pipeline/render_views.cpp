// Pictures of what each camera sees (pipeline.h, render_views).
#include "pointvis/pipeline.h"

namespace pointvis {

VisibleMasksResult render_views(const PointsView& points, std::span<const Camera> cameras,
                                const VisibleMasksSettings& settings, const RenderSettings& render,
                                const RenderedViewCallback& on_image) {
  VisibleMasksSettings s = settings;
  s.full_results = true;
  return compute_visible_masks(points, cameras, s, [&](const VisibleView& v) {
    const Image image = render_visibility(v.camera, v.points, *v.full, s.visibility.gaps, render);
    if (on_image) on_image(v.index, image, v.stats);
  });
}

}  // namespace pointvis
