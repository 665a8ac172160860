// Normals by principal component analysis of each point's nearest neighbours (normals.h). The paper
// takes normals as given (section 2.2) and needs them for back points (2.4); scans have none.
#include "pointvis/normals.h"

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>
#include <queue>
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
// Neighbours per point kept for the orientation graph of consistent_outward: the nearest 6 (of the
// k used for the fit) join a sampled surface into one piece without bridging far across gaps,
// and keep the graph at 24 bytes per point before it is made symmetric.
constexpr std::size_t kGraphDegree = 6;
constexpr std::uint32_t kNoNeighbour = std::numeric_limits<std::uint32_t>::max();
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
}

// The sign rule of one NormalOrientation, and the direction a degenerate point's normal takes.
struct Orienter {
  NormalOrientation mode = NormalOrientation::none;
  Vec3d reference;  // viewpoint, or box centre

  Vec3d preferred_direction(Vec3d p) const {
    switch (mode) {
      case NormalOrientation::toward_viewpoint: return reference - p;
      case NormalOrientation::away_from_center: return p - reference;
      case NormalOrientation::consistent_outward:  // mapped to away_from_center by make_orienter
      case NormalOrientation::none: break;
    }
    return {0, 0, 1};
  }
};

Vec3d box_center(std::span<const Vec3f> positions) {
  const Bounds box = bounding_box(positions);
  return 0.5 * (to_double(box.min) + to_double(box.max));
}

// consistent_outward starts from the per-point away_from_center rule, which also gives its
// degenerate points their direction; the propagation then decides the signs.
Orienter make_orienter(std::span<const Vec3f> positions, const NormalSettings& s) {
  Orienter o;
  o.mode = s.orientation == NormalOrientation::consistent_outward ? NormalOrientation::away_from_center : s.orientation;
  if (o.mode == NormalOrientation::toward_viewpoint) o.reference = s.viewpoint;
  if (o.mode == NormalOrientation::away_from_center) o.reference = box_center(positions);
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

// Unit normal of point i from its neighbourhood, oriented. When `graph_row` is given, it receives
// the nearest kGraphDegree neighbours other than i itself (kNoNeighbour where there are fewer).
PointNormal normal_at(std::size_t i, std::span<const Vec3f> positions, const detail::PointKdTree& tree,
                      std::size_t k, double squared_radius, const Orienter& orienter, Scratch& scratch,
                      std::uint32_t* graph_row) {
  const Vec3f p = positions[i];
  const float query[3] = {p.x, p.y, p.z};
  std::size_t found = tree.knnSearch(query, k, scratch.indices.data(), scratch.squared_distances.data());
  if (squared_radius > 0) {
    std::size_t kept = 0;
    for (std::size_t j = 0; j < found; ++j)
      if (static_cast<double>(scratch.squared_distances[j]) <= squared_radius) scratch.indices[kept++] = scratch.indices[j];
    found = kept;
  }
  if (graph_row) {
    // nanoflann returns the k nearest sorted by distance, so the first ones are the nearest.
    std::size_t stored = 0;
    for (std::size_t j = 0; j < found && stored < kGraphDegree; ++j)
      if (scratch.indices[j] != i) graph_row[stored++] = scratch.indices[j];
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

// Spreads the low 21 bits of v so that two zero bits follow each: bit i moves to bit 3i.
std::uint64_t spread_bits_by_3(std::uint64_t v) {
  v &= 0x1FFFFF;
  v = (v | (v << 32)) & 0x1F00000000FFFFull;
  v = (v | (v << 16)) & 0x1F0000FF0000FFull;
  v = (v | (v << 8)) & 0x100F00F00F00F00Full;
  v = (v | (v << 4)) & 0x10C30C30C30C30C3ull;
  v = (v | (v << 2)) & 0x1249249249249249ull;
  return v;
}

// The points in Morton (Z-curve) order of their position in the bounding box. Visiting them in this
// order keeps consecutive KD-tree queries in the same part of the tree and of the point array:
// on a shuffled million-point cloud the queries run about five times faster than in input order.
// The order changes only which point is computed when, never a result.
std::vector<std::uint32_t> spatial_order(std::span<const Vec3f> positions) {
  const Bounds box = bounding_box(positions);
  const Vec3d lo = to_double(box.min), extent = to_double(box.max) - lo;
  constexpr double kCells = 2097151;  // 2^21 - 1 per axis
  auto cell = [&](double x, double x0, double size) {
    return size > 0 ? static_cast<std::uint64_t>((x - x0) / size * kCells) : std::uint64_t{0};
  };
  struct Keyed {
    std::uint64_t key;
    std::uint32_t index;
  };
  std::vector<Keyed> keyed(positions.size());
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const Vec3d p = to_double(positions[i]);
    keyed[i] = {spread_bits_by_3(cell(p.x, lo.x, extent.x)) | (spread_bits_by_3(cell(p.y, lo.y, extent.y)) << 1) |
                    (spread_bits_by_3(cell(p.z, lo.z, extent.z)) << 2),
                static_cast<std::uint32_t>(i)};
  }
  std::sort(keyed.begin(), keyed.end(),
            [](const Keyed& a, const Keyed& b) { return a.key != b.key ? a.key < b.key : a.index < b.index; });
  std::vector<std::uint32_t> order(positions.size());
  for (std::size_t i = 0; i < keyed.size(); ++i) order[i] = keyed[i].index;
  return order;
}

// ---- consistent_outward ---------------------------------------------------------------------------

// The neighbour lists made symmetric (j lists i or i lists j), as compressed rows: the
// neighbours of i are nodes[begin[i]] .. nodes[begin[i + 1] - 1]. A pair that lists each other
// appears twice, which only costs a stale queue entry below.
struct Adjacency {
  std::vector<std::size_t> begin;
  std::vector<std::uint32_t> nodes;
};

Adjacency symmetric_adjacency(std::span<const std::uint32_t> lists, std::size_t point_count) {
  Adjacency a;
  a.begin.assign(point_count + 1, 0);
  for (std::size_t i = 0; i < point_count; ++i)
    for (std::size_t slot = 0; slot < kGraphDegree; ++slot)
      if (const std::uint32_t j = lists[i * kGraphDegree + slot]; j != kNoNeighbour) {
        ++a.begin[i + 1];
        ++a.begin[j + 1];
      }
  for (std::size_t i = 0; i < point_count; ++i) a.begin[i + 1] += a.begin[i];
  a.nodes.resize(a.begin[point_count]);
  std::vector<std::size_t> next(a.begin.begin(), a.begin.end() - 1);
  for (std::size_t i = 0; i < point_count; ++i)
    for (std::size_t slot = 0; slot < kGraphDegree; ++slot)
      if (const std::uint32_t j = lists[i * kGraphDegree + slot]; j != kNoNeighbour) {
        a.nodes[next[i]++] = j;
        a.nodes[next[j]++] = static_cast<std::uint32_t>(i);
      }
  return a;
}

// Hoppe, DeRose, Duchamp, McDonald, Stuetzle, "Surface reconstruction from unorganized points"
// (SIGGRAPH 1992), section 3.3: orient along a minimum spanning tree of the neighbour graph with
// edge cost 1 - |n_i . n_j|, so that the sign crosses between nearly parallel normals first and
// reaches creases and thin parts last. Prim's algorithm from the lowest unvisited index, one
// connected piece at a time; ties go to the lower index, so the result is fixed. Hoppe roots the
// tree at the point of largest z with its normal up; we instead turn each piece as a whole so that
// most of its normals face away from the box centre, a vote that one stray top point cannot lose.
void orient_consistently(std::span<const Vec3f> positions, std::span<Vec3f> normals, const Adjacency& graph,
                         Vec3d center, std::vector<std::uint32_t>& piece_of) {
  piece_of.assign(positions.size(), 0);
  std::uint32_t pieces = 0;
  struct Edge {
    float cost;
    std::uint32_t node, parent;
  };
  auto later = [](const Edge& a, const Edge& b) {
    if (a.cost != b.cost) return a.cost > b.cost;
    if (a.node != b.node) return a.node > b.node;
    return a.parent > b.parent;
  };
  std::priority_queue<Edge, std::vector<Edge>, decltype(later)> frontier(later);
  std::vector<std::uint8_t> visited(positions.size(), 0);
  std::vector<std::uint32_t> piece;
  for (std::size_t seed = 0; seed < positions.size(); ++seed) {
    if (visited[seed]) continue;
    piece.clear();
    frontier.push({0, static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed)});
    while (!frontier.empty()) {
      const Edge e = frontier.top();
      frontier.pop();
      if (visited[e.node]) continue;
      visited[e.node] = 1;
      piece.push_back(e.node);
      Vec3f& n = normals[e.node];
      if (dot(n, normals[e.parent]) < 0) n = -n;
      for (std::size_t a = graph.begin[e.node]; a < graph.begin[e.node + 1]; ++a) {
        const std::uint32_t j = graph.nodes[a];
        if (!visited[j]) frontier.push({1.0f - std::abs(dot(n, normals[j])), j, e.node});
      }
    }
    std::int64_t outward_votes = 0;
    for (std::uint32_t i : piece) {
      const double facing = dot(to_double(normals[i]), to_double(positions[i]) - center);
      outward_votes += facing > 0 ? 1 : (facing < 0 ? -1 : 0);
    }
    if (outward_votes < 0)
      for (std::uint32_t i : piece) normals[i] = -normals[i];
    for (std::uint32_t i : piece) piece_of[i] = pieces;
    ++pieces;
  }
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
  // Unusable points (NaN or infinite coordinates, PointCloud) keep their slot with "no normal" and
  // are no one's neighbour: the usable ones are estimated on their own and put back in place.
  const std::size_t usable = static_cast<std::size_t>(std::count_if(positions.begin(), positions.end(), is_usable_position));
  if (usable < positions.size()) {
    std::vector<Vec3f> kept;
    kept.reserve(usable);
    for (const Vec3f& p : positions)
      if (is_usable_position(p)) kept.push_back(p);
    NormalEstimate part = estimate_normals(kept, settings);
    NormalEstimate estimate;
    estimate.unusable = positions.size() - usable;
    estimate.degenerate = part.degenerate;
    estimate.normals.assign(positions.size(), Vec3f{0, 0, 0});
    // One piece more than the estimate has holds the unusable points; it never sees a camera.
    std::uint32_t unusable_piece = 0;
    for (std::uint32_t p : part.piece) unusable_piece = std::max(unusable_piece, p + 1);
    const bool pieces = settings.orientation == NormalOrientation::consistent_outward;
    if (pieces) estimate.piece.assign(positions.size(), unusable_piece);
    for (std::size_t i = 0, j = 0; i < positions.size(); ++i) {
      if (!is_usable_position(positions[i])) continue;
      estimate.normals[i] = part.normals[j];
      if (pieces) estimate.piece[i] = part.piece[j];
      ++j;
    }
    return estimate;
  }
  NormalEstimate estimate;
  if (positions.empty()) return estimate;
  estimate.normals.resize(positions.size());

  const detail::PointSpanAdaptor dataset{positions};
  const detail::PointKdTree tree(3, dataset, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  const Orienter orienter = make_orienter(positions, settings);
  const std::size_t k = std::min<std::size_t>(static_cast<std::size_t>(settings.k), positions.size());
  const double squared_radius = settings.radius * settings.radius;
  const std::vector<std::uint32_t> order = spatial_order(positions);
  const bool consistent = settings.orientation == NormalOrientation::consistent_outward;
  std::vector<std::uint32_t> graph_lists(consistent ? positions.size() * kGraphDegree : 0, kNoNeighbour);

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
      for (std::size_t j = chunk * kPointsPerChunk; j < end; ++j) {
        const std::size_t i = order[j];
        const PointNormal n = normal_at(i, positions, tree, k, squared_radius, orienter, scratch[worker],
                                        consistent ? graph_lists.data() + i * kGraphDegree : nullptr);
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

  if (consistent) {
    const Adjacency graph = symmetric_adjacency(graph_lists, positions.size());
    graph_lists = {};
    orient_consistently(positions, estimate.normals, graph, orienter.reference, estimate.piece);
  }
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
