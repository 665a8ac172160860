// Normals by principal component analysis of each point's nearest neighbours (normals.h). The paper
// takes normals as given (section 2.2) and needs them for back points (2.4); scans have none.
#include "pointvis/normals.h"

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include <Eigen/Eigenvalues>

#include "normals/point_kd_tree.h"
#include "pointvis/error.h"
#include "pointvis/point_cloud.h"

namespace pointvis {
namespace {

// A neighbourhood whose spread across its main axis is below this fraction of the spread along it
// (ratio of standard deviations, squared for the eigenvalues) is a line: its plane is undefined.
constexpr double kLineEigenvalueRatio = 1e-8;  // (1e-4)^2
// Points per unit of work handed to a thread: large enough that the shared counter is touched
// rarely, small enough that threads finish together on uneven clouds.
constexpr std::size_t kPointsPerChunk = 2048;

void check_settings(const NormalSettings& s) {
  if (s.k < kMinNormalNeighbours || s.k > kMaxNormalNeighbours)
    throw_bad_argument("normal estimation: k = " + std::to_string(s.k) + "; expected a neighbour count in [" +
                       std::to_string(kMinNormalNeighbours) + ", " + std::to_string(kMaxNormalNeighbours) + "]");
  if (!std::isfinite(s.radius) || s.radius < 0)
    throw_bad_argument("normal estimation: radius = " + std::to_string(s.radius) +
                       "; expected 0 (k nearest only) or a positive finite distance");
  if (s.threads < 0 || s.threads > kMaxNormalThreads)
    throw_bad_argument("normal estimation: threads = " + std::to_string(s.threads) + "; expected 0 (all cores) to " +
                       std::to_string(kMaxNormalThreads));
  if (s.orientation == NormalOrientation::toward_viewpoint && !is_finite(s.viewpoint))
    throw_bad_argument("normal estimation: the viewpoint has a NaN or infinite coordinate; expected a finite position");
}

void check_positions(std::span<const Vec3f> positions) {
  if (positions.size() >= std::numeric_limits<std::uint32_t>::max())
    throw_bad_argument("normal estimation: " + std::to_string(positions.size()) +
                       " points; at most 4294967294 are supported (32-bit indices)");
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const Vec3f p = positions[i];
    if (is_finite(p)) continue;
    const char axis = !std::isfinite(p.x) ? 'x' : (!std::isfinite(p.y) ? 'y' : 'z');
    const float value = axis == 'x' ? p.x : (axis == 'y' ? p.y : p.z);
    ErrorLocation where;
    where.file = "<positions>";
    where.element = static_cast<std::int64_t>(i);
    where.element_name = "point";
    throw_bad_input(where, std::string("coordinate ") + axis + " is " + (std::isnan(value) ? "NaN" : "infinite") +
                               "; expected finite coordinates to estimate normals");
  }
}

// The sign rule of one NormalOrientation, and the direction a degenerate point's normal takes.
struct Orienter {
  NormalOrientation mode = NormalOrientation::none;
  Vec3d reference;  // viewpoint, or box centre

  Vec3d preferred_direction(Vec3d p) const {
    switch (mode) {
      case NormalOrientation::toward_viewpoint: return reference - p;
      case NormalOrientation::away_from_center: return p - reference;
      case NormalOrientation::none: break;
    }
    return {0, 0, 1};
  }
};

Orienter make_orienter(std::span<const Vec3f> positions, const NormalSettings& s) {
  Orienter o;
  o.mode = s.orientation;
  if (s.orientation == NormalOrientation::toward_viewpoint) o.reference = s.viewpoint;
  if (s.orientation == NormalOrientation::away_from_center && !positions.empty()) {
    const Bounds box = bounding_box(positions);
    o.reference = 0.5 * (to_double(box.min) + to_double(box.max));
  }
  return o;
}

Vec3d from_eigen(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// Per-thread scratch, allocated before the threads start so that workers never allocate.
struct Scratch {
  std::vector<std::uint32_t> indices;
  std::vector<float> squared_distances;
};

struct PointNormal {
  Vec3d normal;  // unit
  bool degenerate = false;
};

// Unit normal of point i from its neighbourhood, oriented.
PointNormal normal_at(std::size_t i, std::span<const Vec3f> positions, const detail::PointKdTree& tree,
                      std::size_t k, double squared_radius, const Orienter& orienter, Scratch& scratch) {
  const Vec3f p = positions[i];
  const float query[3] = {p.x, p.y, p.z};
  std::size_t found = tree.knnSearch(query, k, scratch.indices.data(), scratch.squared_distances.data());
  if (squared_radius > 0) {
    std::size_t kept = 0;
    for (std::size_t j = 0; j < found; ++j)
      if (static_cast<double>(scratch.squared_distances[j]) <= squared_radius) scratch.indices[kept++] = scratch.indices[j];
    found = kept;
  }

  const Vec3d position = to_double(p);
  Vec3d preferred = normalize(orienter.preferred_direction(position));
  if (preferred == Vec3d{}) preferred = {0, 0, 1};
  PointNormal result{preferred, true};
  if (found < 3) return result;

  // Covariance about the neighbourhood mean, in double: positions far from the origin lose
  // nothing in the differences, and float sums of squares would.
  Vec3d mean;
  for (std::size_t j = 0; j < found; ++j) mean = mean + to_double(positions[scratch.indices[j]]);
  mean = mean * (1.0 / static_cast<double>(found));
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (std::size_t j = 0; j < found; ++j) {
    const Vec3d d = to_double(positions[scratch.indices[j]]) - mean;
    const Eigen::Vector3d e(d.x, d.y, d.z);
    covariance.noalias() += e * e.transpose();
  }
  // compute() (tridiagonalisation + QR) rather than computeDirect(): the closed form loses the
  // small eigenvector's accuracy exactly when the neighbourhood is flat, the usual case here.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
  const Eigen::Vector3d eigenvalues = solver.eigenvalues();  // ascending
  if (solver.info() != Eigen::Success || !(eigenvalues(2) > 0)) return result;  // all on one spot

  Vec3d normal = from_eigen(solver.eigenvectors().col(0));
  const bool on_a_line = eigenvalues(1) <= kLineEigenvalueRatio * eigenvalues(2);
  if (on_a_line) {
    // Any direction across the line fits; take the preferred one, made perpendicular to it.
    const Vec3d along = from_eigen(solver.eigenvectors().col(2));
    const Vec3d across = preferred - dot(preferred, along) * along;
    if (length(across) > 1e-6) normal = across;
  }
  if (orienter.mode != NormalOrientation::none && dot(normal, preferred) < 0) normal = -normal;
  result.normal = normalize(normal);
  result.degenerate = on_a_line;
  return result;
}

int worker_count(int requested, std::size_t points) {
  unsigned threads = requested > 0 ? static_cast<unsigned>(requested) : std::thread::hardware_concurrency();
  const std::size_t chunks = (points + kPointsPerChunk - 1) / kPointsPerChunk;
  return static_cast<int>(std::clamp<std::size_t>(std::min<std::size_t>(threads, chunks), 1, kMaxNormalThreads));
}

}  // namespace

NormalEstimate estimate_normals(std::span<const Vec3f> positions, const NormalSettings& settings) {
  check_settings(settings);
  check_positions(positions);
  NormalEstimate estimate;
  if (positions.empty()) return estimate;
  estimate.normals.resize(positions.size());

  const detail::PointSpanAdaptor dataset{positions};
  const detail::PointKdTree tree(3, dataset, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  const Orienter orienter = make_orienter(positions, settings);
  const std::size_t k = std::min<std::size_t>(static_cast<std::size_t>(settings.k), positions.size());
  const double squared_radius = settings.radius * settings.radius;

  const int workers = worker_count(settings.threads, positions.size());
  std::vector<Scratch> scratch(static_cast<std::size_t>(workers));
  for (Scratch& s : scratch) {
    s.indices.resize(k);
    s.squared_distances.resize(k);
  }
  std::vector<std::size_t> degenerate(static_cast<std::size_t>(workers), 0);
  std::atomic<std::size_t> next_chunk{0};
  const std::size_t chunk_count = (positions.size() + kPointsPerChunk - 1) / kPointsPerChunk;

  // Each point's normal depends only on the tree and the point, and is written to its own slot,
  // so how chunks fall to threads changes nothing in the result.
  auto work = [&](std::size_t worker) {
    std::size_t worker_degenerate = 0;
    for (std::size_t chunk = next_chunk++; chunk < chunk_count; chunk = next_chunk++) {
      const std::size_t end = std::min(positions.size(), (chunk + 1) * kPointsPerChunk);
      for (std::size_t i = chunk * kPointsPerChunk; i < end; ++i) {
        const PointNormal n = normal_at(i, positions, tree, k, squared_radius, orienter, scratch[worker]);
        estimate.normals[i] = to_float(n.normal);
        worker_degenerate += n.degenerate ? 1 : 0;
      }
    }
    degenerate[worker] = worker_degenerate;
  };

  std::vector<std::thread> threads;
  threads.reserve(static_cast<std::size_t>(workers - 1));
  try {
    for (int w = 1; w < workers; ++w) threads.emplace_back(work, static_cast<std::size_t>(w));
  } catch (const std::system_error&) {
    // The system refused another thread: the ones started and this one share the work instead.
  }
  work(0);
  for (std::thread& t : threads) t.join();

  for (std::size_t d : degenerate) estimate.degenerate += d;
  return estimate;
}

std::size_t orient_normals_toward(std::span<const Vec3f> positions, std::span<Vec3f> normals, Vec3d viewpoint) {
  assert(positions.size() == normals.size());
  std::size_t flipped = 0;
  for (std::size_t i = 0; i < normals.size(); ++i) {
    if (dot(to_double(normals[i]), viewpoint - to_double(positions[i])) < 0) {
      normals[i] = -normals[i];
      ++flipped;
    }
  }
  return flipped;
}

std::size_t orient_normals_away_from(std::span<const Vec3f> positions, std::span<Vec3f> normals, Vec3d center) {
  assert(positions.size() == normals.size());
  std::size_t flipped = 0;
  for (std::size_t i = 0; i < normals.size(); ++i) {
    if (dot(to_double(normals[i]), to_double(positions[i]) - center) < 0) {
      normals[i] = -normals[i];
      ++flipped;
    }
  }
  return flipped;
}

}  // namespace pointvis
