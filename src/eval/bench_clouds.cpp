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

#include "pointvis/error.h"
#include "pointvis/eval.h"

namespace pointvis {
namespace {

// splitmix64's finaliser over (seed, counter): a counter-based generator, so the value for point i
// does not depend on how many points came before it.
std::uint64_t hash64(std::uint64_t seed, std::uint64_t counter) {
  std::uint64_t z = seed * 0x9e3779b97f4a7c15ULL + counter * 0xd1b54a32d192ed03ULL + 0x632be59bd9b4e019ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// Uniform in (0, 1]: never 0, so its logarithm is finite.
double uniform_open_zero(std::uint64_t bits) { return static_cast<double>((bits >> 11) + 1) * 0x1.0p-53; }

}  // namespace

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
  return {paper, ours, cull_depth};
}

}  // namespace pointvis
