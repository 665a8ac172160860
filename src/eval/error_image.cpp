// Where an operator is wrong, as a picture (issue 3): true positives, misses and false claims.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/eval.h"

namespace pointvis {

Image error_image(const Camera& world_camera, const PointsView& world_points, std::span<const std::uint8_t> predicted,
                  std::span<const std::uint8_t> truth, const ErrorImageSettings& settings) {
  // A camera in world coordinates meets positions relative to the cloud's origin here, once.
  const LocalFrame local = in_local_frame(world_camera, world_points);
  const Camera& camera = local.camera;
  const PointsView& points = local.points;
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
  render.material.base_color = settings.true_positive;
  render.shading = true;  // shape, where the operator is right
  render.material.specular = 0;  // highlights would wash the class colour out to white
  Framebuffer found = make_framebuffer(camera, settings.background);
  draw_points(found, camera, uncoloured, true_positive, render);

  render.splat_size = settings.error_splat_size;
  render.shading = false;  // errors in flat, saturated colours
  render.material.base_color = settings.false_negative;
  Framebuffer missed = make_framebuffer(camera, settings.background);
  draw_points(missed, camera, uncoloured, false_negative, render);
  // Over the found points whatever their depth: a miss is truly visible, so nothing visible lies in
  // front of it by more than the truth's tolerance, and a one-point-per-pixel operator's misses sit
  // in the pixels of the points it found (issue 9: 2,477 misses must not show as 30 blue pixels).
  for (std::size_t pixel = 0; pixel < found.depth.size(); ++pixel)
    if (!std::isinf(missed.depth[pixel]))
      for (std::size_t c = 0; c < 3; ++c) found.color.rgb[3 * pixel + c] = missed.color.rgb[3 * pixel + c];

  render.material.base_color = settings.false_positive;
  render.depth_test = false;
  draw_points(found, camera, uncoloured, false_positive, render);
  return std::move(found.color);
}

}  // namespace pointvis
