// The benchmark's harder clouds (issue 3): noisy positions, non-uniform density, and the
// operators compared on them.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "pointvis/bench.h"
#include "pointvis/error.h"
#include "pointvis/eval.h"
#include "random.h"

namespace pointvis {

using detail::hash64;
using detail::uniform_open_zero;

void add_position_noise(std::span<Vec3f> positions, double sigma, std::uint64_t seed) {
  if (!(std::isfinite(sigma) && sigma >= 0))
    throw_bad_argument("position noise: sigma = " + std::to_string(sigma) + "; expected a finite number >= 0");
  if (sigma == 0) return;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    // Two Box-Muller pairs give four independent normals; three are used.
    double normal[4];
    for (std::uint64_t pair = 0; pair < 2; ++pair) {
      const double r = std::sqrt(-2.0 * std::log(uniform_open_zero(hash64(seed, 4 * i + 2 * pair))));
      const double angle = 2.0 * std::numbers::pi * uniform_open_zero(hash64(seed, 4 * i + 2 * pair + 1));
      normal[2 * pair] = r * std::cos(angle);
      normal[2 * pair + 1] = r * std::sin(angle);
    }
    Vec3f& p = positions[i];
    p = {static_cast<float>(p.x + sigma * normal[0]), static_cast<float>(p.y + sigma * normal[1]),
         static_cast<float>(p.z + sigma * normal[2])};
  }
}

std::vector<std::uint32_t> nonuniform_subset(std::span<const Vec3f> positions, double keep_fraction,
                                             std::uint64_t seed) {
  if (!(keep_fraction >= 0 && keep_fraction <= 1))
    throw_bad_argument("non-uniform subset: keep_fraction = " + std::to_string(keep_fraction) +
                       "; expected a number in [0, 1]");
  if (positions.size() > std::numeric_limits<std::uint32_t>::max())
    throw_bad_argument("non-uniform subset: expected fewer than 2^32 points");
  std::vector<std::uint32_t> kept;
  if (positions.empty()) return kept;
  const Bounds box = bounding_box(positions);
  const double center_x = 0.5 * (static_cast<double>(box.min.x) + box.max.x);
  // The high half of the hash bits against the fraction; a different stream from the noise's.
  const std::uint64_t stream = seed ^ 0x5bd1e9955bd1e995ULL;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const bool dense_half = positions[i].x < center_x;
    if (dense_half || uniform_open_zero(hash64(stream, i)) <= keep_fraction)
      kept.push_back(static_cast<std::uint32_t>(i));
  }
  return kept;
}

std::size_t add_outliers(PointCloud& cloud, double fraction, std::uint64_t seed) {
  if (!(fraction >= 0 && fraction <= 1))
    throw_bad_argument("outliers: fraction = " + std::to_string(fraction) + "; expected a number in [0, 1]");
  const std::size_t n = cloud.size();
  const auto count = static_cast<std::size_t>(std::llround(fraction * static_cast<double>(n)));
  if (count == 0) return 0;
  const Bounds box = bounding_box(cloud.positions);
  const Vec3d lo = to_double(box.min), extent = to_double(box.max) - lo;
  const std::uint64_t stream = seed ^ 0x4f1bbcdcbfa53e0bULL;
  for (std::size_t k = 0; k < count; ++k) {
    auto u = [&](std::uint64_t axis) { return uniform_open_zero(hash64(stream, 8 * k + axis)); };
    cloud.positions.push_back(to_float(lo + Vec3d{u(0) * extent.x, u(1) * extent.y, u(2) * extent.z}));
    if (cloud.has_normals()) {
      // A uniform direction: z uniform in [-1, 1], angle uniform.
      const double z = 2 * u(3) - 1, phi = 2 * std::numbers::pi * u(4), r = std::sqrt(std::max(0.0, 1 - z * z));
      cloud.normals.push_back(to_float(Vec3d{r * std::cos(phi), r * std::sin(phi), z}));
    }
    if (cloud.has_colors()) cloud.colors.push_back({128, 128, 128});
    for (ScalarAttribute& a : cloud.extra) a.values.push_back(0);
  }
  return count;
}

PointCloud select_points(const PointCloud& cloud, std::span<const std::uint32_t> indices) {
  PointCloud out;
  out.positions.reserve(indices.size());
  for (std::uint32_t i : indices) {
    if (i >= cloud.size())
      throw_bad_argument("select_points: index " + std::to_string(i) + " is out of range for " +
                         std::to_string(cloud.size()) + " points");
    out.positions.push_back(cloud.positions[i]);
    if (cloud.has_normals()) out.normals.push_back(cloud.normals[i]);
    if (cloud.has_colors()) out.colors.push_back(cloud.colors[i]);
  }
  for (const ScalarAttribute& a : cloud.extra) {
    ScalarAttribute b{a.name, a.type, {}};
    b.values.reserve(indices.size());
    for (std::uint32_t i : indices) b.values.push_back(a.values[i]);
    out.extra.push_back(std::move(b));
  }
  return out;
}

std::vector<NamedOperator> standard_operators(double paper_k) {
  NamedOperator paper{"paper", {}};
  paper.settings.mode = VisibilityMode::pixel;
  paper.settings.window.k = paper_k;

  NamedOperator ours{"ours", {}};
  ours.settings.mode = VisibilityMode::surface;
  ours.estimates_missing_normals = true;

  NamedOperator cull_depth{"paper-cull-depth", {}};
  cull_depth.settings.mode = VisibilityMode::pixel;
  cull_depth.settings.stages.window = false;
  // The trivial baseline every table shows: an operator that does not beat it is not working.
  NamedOperator in_view{"in-view", {}};
  in_view.settings.mode = VisibilityMode::pixel;
  in_view.settings.stages = {false, false, false};
  return {paper, ours, cull_depth, in_view};
}

std::vector<NamedOperator> alternative_operators(bool with_sensors) {
  auto surface = [](const char* name, ViewOrientation orientation, bool follows_cloud) {
    NamedOperator op{name, {}};
    op.settings.mode = VisibilityMode::surface;
    op.estimates_missing_normals = true;
    op.orientation = orientation;
    op.follows_cloud = follows_cloud;
    return op;
  };
  std::vector<NamedOperator> ops = {surface("ours-global", ViewOrientation::patch_votes, false),
                                    surface("ours-toward-camera", ViewOrientation::toward_camera, true),
                                    surface("ours-batch-votes", ViewOrientation::batch_votes, false)};
  if (with_sensors) ops.push_back(surface("ours-sensors", ViewOrientation::toward_sensors, true));
  return ops;
}

}  // namespace pointvis
