// Where an operator is wrong, as a picture (issue 3): true positives, misses and false claims.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/eval.h"

namespace pointvis {

Image error_image(const Camera& camera, const PointsView& points, std::span<const std::uint8_t> predicted,
                  std::span<const std::uint8_t> truth, const ErrorImageSettings& settings) {
  if (predicted.size() != points.size() || truth.size() != points.size())
    throw_bad_argument("error_image: masks of " + std::to_string(predicted.size()) + " and " +
                       std::to_string(truth.size()) + " entries for " + std::to_string(points.size()) +
                       " points; expected one per point");
  const std::size_t n = points.size();
  std::vector<std::uint8_t> true_positive(n), false_negative(n), false_positive(n);
  for (std::size_t i = 0; i < n; ++i) {
    const bool p = predicted[i] != 0, t = truth[i] != 0;
    true_positive[i] = p && t;
    false_negative[i] = !p && t;
    false_positive[i] = p && !t;
  }
  // The class colour replaces the cloud's own colours: draw from a view without them.
  const PointsView uncoloured{points.positions, points.normals, {}};

  RenderSettings render;
  render.background = settings.background;
  render.splat_size = settings.splat_size;
  Framebuffer frame = make_framebuffer(camera, settings.background);

  render.material.base_color = settings.true_positive;
  render.shading = true;  // shape, where the operator is right
  draw_points(frame, camera, uncoloured, true_positive, render);

  render.shading = false;  // errors in flat, saturated colours
  render.material.base_color = settings.false_negative;
  draw_points(frame, camera, uncoloured, false_negative, render);

  render.material.base_color = settings.false_positive;
  render.depth_test = false;
  draw_points(frame, camera, uncoloured, false_positive, render);
  return std::move(frame.color);
}

}  // namespace pointvis
