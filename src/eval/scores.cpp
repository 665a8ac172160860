// Point- and pixel-level scores of a predicted visibility mask against the truth (issue 3).
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/eval.h"
#include "core/projection.h"

namespace pointvis {
namespace {

void check_lengths(std::size_t predicted, std::size_t truth, const char* what) {
  if (predicted != truth)
    throw_bad_argument(std::string(what) + ": the predicted mask has " + std::to_string(predicted) +
                       " entries and the truth " + std::to_string(truth) + "; expected one per point in both");
}

double ratio_or(std::size_t numerator, std::size_t denominator, double empty) {
  return denominator == 0 ? empty : static_cast<double>(numerator) / static_cast<double>(denominator);
}

}  // namespace

VisibilityScores score_visibility(std::span<const std::uint8_t> predicted, std::span<const std::uint8_t> truth) {
  check_lengths(predicted.size(), truth.size(), "score_visibility");
  VisibilityScores s;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const bool p = predicted[i] != 0, t = truth[i] != 0;
    if (p && t) ++s.true_positives;
    else if (p) ++s.false_positives;
    else if (t) ++s.false_negatives;
    else ++s.true_negatives;
  }
  s.precision = ratio_or(s.true_positives, s.true_positives + s.false_positives, 1);
  s.recall = ratio_or(s.true_positives, s.true_positives + s.false_negatives, 1);
  s.f1 = s.precision + s.recall > 0 ? 2 * s.precision * s.recall / (s.precision + s.recall) : 0;
  s.accuracy = ratio_or(s.true_positives + s.true_negatives, truth.size(), 1);
  return s;
}

PixelScores score_pixels(const Camera& camera, std::span<const Vec3f> positions, std::span<const std::uint8_t> predicted,
                         std::span<const std::uint8_t> truth) {
  validate_camera(camera);
  check_lengths(predicted.size(), truth.size(), "score_pixels");
  if (positions.size() != truth.size())
    throw_bad_argument("score_pixels: " + std::to_string(positions.size()) + " positions for masks of " +
                       std::to_string(truth.size()) + " entries; expected one per point");
  if (positions.size() >= kNoPoint)
    throw_bad_argument("score_pixels: " + std::to_string(positions.size()) + " points; expected fewer than 2^32 - 1");

  const detail::ProjectionMatrix projection = detail::projection_matrix(camera);
  const std::size_t pixels = static_cast<std::size_t>(camera.width) * static_cast<std::size_t>(camera.height);
  std::vector<float> displayed_depth(pixels, std::numeric_limits<float>::infinity());
  std::vector<std::uint32_t> displayed(pixels, kNoPoint);
  std::vector<std::uint8_t> covered(pixels, 0);
  PixelScores s;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    if (!predicted[i] && !truth[i]) continue;
    std::uint32_t pixel = 0;
    float depth = 0;
    if (!detail::project_to_pixel(projection, camera.width, camera.height, positions[i], pixel, depth)) continue;
    if (truth[i]) {
      ++s.truly_visible;
      covered[pixel] = 1;
    }
    // Strictly nearer replaces, so of equal depths the lower index stays (as in draw_points).
    if (predicted[i] && depth < displayed_depth[pixel]) {
      displayed_depth[pixel] = depth;
      displayed[pixel] = static_cast<std::uint32_t>(i);
    }
  }
  for (std::size_t p = 0; p < pixels; ++p) {
    s.covered_pixels += covered[p];
    if (displayed[p] == kNoPoint) continue;
    ++s.displayed_pixels;
    if (truth[displayed[p]]) ++s.displayed_visible;
  }
  s.pixel_precision = ratio_or(s.displayed_visible, s.displayed_pixels, 1);
  s.pixel_recall = ratio_or(s.displayed_visible, s.covered_pixels, 1);
  s.recall_ceiling = ratio_or(s.covered_pixels, s.truly_visible, 1);
  s.density = ratio_or(s.truly_visible, s.covered_pixels, 0);
  return s;
}

}  // namespace pointvis
