// Typical point spacing, used to derive the surface-mode depth tolerance from the data.
//
// The answer is the median, over a deterministic sample of the points, of each sample point's exact
// distance to its nearest other point (distance 0, a duplicate, carries no spacing and is skipped).
// Exact nearest neighbours need every point near each sample, but not an index over the whole
// cloud: with a search radius r and grid cells of side 2r, every point within r of a sample lies in
// the 2 x 2 x 2 block of cells that holds the sample's cube of half-side r. So the few thousand
// samples mark those cells in a small table, and one streaming pass over the points (a test in a
// 32 KiB bitmap per point, which stays in the L1 cache) measures only the points that fall in a
// marked cell. A sample whose nearest point found is within r has its exact answer; once more than
// half the samples do, the median is exact too (every unresolved sample's distance exceeds r, so
// it sorts after the median). Otherwise r grows and the pass repeats; r starts from the samples'
// spacing among themselves, so one pass is the rule.
// Hand-written: no packaged library answers "median nearest-neighbour distance of a sample" without
// building a k-d tree over every point, which costs 10-20 x this pass.
#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <vector>

#include "core/parallel_for.h"
#include "pointvis/visibility.h"
#include "spacing_sample.h"
#include "visibility/density_spread.h"

namespace pointvis {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Grid coordinates are clamped to +-kHalfRange so that three of them pack into one 64-bit key; the
// radius is kept large enough that every sample's cell is well inside that range (below), so a
// clamped point is farther than r from every sample and the clamp changes no answer.
constexpr std::int64_t kHalfRange = std::int64_t{1} << 20;
constexpr double kSampleRangeCells = double(std::int64_t{1} << 19);
constexpr std::uint64_t kEmptyKey = ~std::uint64_t{0};
// A found distance counts as exact when it is below r by more than the rounding of the cell index.
constexpr double kExactMargin = 1 + 1e-6;
// Points per range of the parallel pass: each range clears and merges one distance per sample.
constexpr std::size_t kGrain = std::size_t{1} << 18;
// sampled_sparse_area: the neighbourhood each sample point counts its neighbours in, in spacings
// (on an even random sample of a surface, whose median nearest-neighbour distance is 0.47 /
// sqrt(density), about 0.22 pi 12^2 = 100 points: a count's Poisson noise is a tenth of it); how
// many times sparser than the median count a count must be to be sparse (spacings 2x apart); and
// the fewest points a neighbourhood of a surface holds (fewer: outliers, not a surface).
constexpr double kDensityRadiusSpacings = 12;
constexpr double kSparseDensityRatio = 4;
constexpr std::uint32_t kSurfaceMinCount = 3;
// Its sample: 512 draws of estimate_point_spacing's sequence (the first quarter of its draws where
// the cloud has more than 2048 points). The area fraction it estimates needs no more; the pass
// measures a quarter as many neighbourhoods. Past kSparseAreaPointsPerPass
// points, it counts every stride-th (at most every kSparseAreaMaxStride-th). Measured on 10^6
// points (2 threads): every point 7.5 ms, every 4th 3.6 ms, every 8th 2.2 ms.
constexpr std::size_t kSparseAreaSamples = kSpacingSamples / 4;
constexpr std::size_t kSparseAreaPointsPerPass = 125000;
constexpr std::size_t kSparseAreaMaxStride = 8;

// sample_surface's tangent offsets: each sample point measures the offsets of the points within
// this many spacings (on an even random sample of a surface about 0.22 pi 1.5^2 = 1.6 points), so
// that a curved surface's bend stays small: 1.5 spacings from a point of a sphere of radius 10
// spacings it is 0.11 spacings, and it grows with the square of the distance while noise does not.
// At 3 spacings the vertices of the 2,903-vertex cow read 0.50, as much as noise of 0.1 % of the
// dragon's diagonal; at 1.5, 0.20 against that noise's 0.38. At least kMinOffsets give a median.
constexpr double kOffsetRadiusSpacings = 1.5;
constexpr std::size_t kMinOffsets = 20;

std::uint64_t hash_key(std::uint64_t key) { return key * 0x9E3779B97F4A7C15ull; }

// The sparse fraction of the area from the sample points' neighbour counts: each sample point
// stands for the area its neighbourhood's points share, 1 / count of it.
double sparse_area_of(std::span<const std::uint32_t> count) {
  std::vector<std::uint32_t> sorted(count.begin(), count.end());
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
  const double typical = sorted[sorted.size() / 2];
  double area = 0, sparse = 0;
  for (const std::uint32_t c : count) {
    if (c < kSurfaceMinCount) continue;
    area += 1.0 / c;
    if (c * kSparseDensityRatio <= typical) sparse += 1.0 / c;
  }
  return area > 0 ? sparse / area : 0;
}

// Points per block of MarkedCells::for_samples_near_block.
constexpr std::size_t kFilterBlock = 64;

// MarkedCells's cell key of each point of a block (keys[k]) and whether the cell passes its filter
// (pass[k]; 0 for an unusable point), in MarkedCells::coord's and pack's arithmetic: a point's
// clamped coordinates lie in [0, 2 kHalfRange), so the 32-bit conversion truncates as the 64-bit one
// does and pack's second clamp changes nothing; a NaN fails the lower clamp's comparison and becomes
// 0, so none reaches a conversion. Every step of the keys' loop is a select, so it vectorises in the
// AVX2 clone (compiled for the x86-64 baseline too, chosen at load time); the answers are the same
// as for_samples_near's, point by point.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("avx2", "default")))
#endif
void filter_block(const Vec3f* p, std::size_t count, double ox, double oy, double oz, double inv, int filter_shift,
                  const std::uint64_t* filter, std::uint64_t* keys, std::uint8_t* pass) {
  constexpr double kTop = double(2 * kHalfRange - 1);
  std::uint8_t usable[kFilterBlock];
  // The keys, in a loop of their own: the filter's loads below would keep it from vectorising.
  for (std::size_t k = 0; k < count; ++k) {
    const float x = p[k].x, y = p[k].y, z = p[k].z;
    // 0 for a finite point, NaN otherwise: one comparison (a combination of boolean masks, or a
    // select on this one feeding the arithmetic, keeps GCC 12 from vectorising). An unusable
    // point's NaN or infinite coordinate needs no select: the clamps take it into the range.
    const float finite = (x - x) + (y - y) + (z - z);
    usable[k] = finite == 0 ? 1 : 0;
    auto cell = [&](float v, double o) {
      const double c = (double(v) - o) * inv + double(kHalfRange);
      const double above = c > 0.0 ? c : 0.0;
      return std::uint64_t(std::uint32_t(std::int32_t(above < kTop ? above : kTop)));
    };
    keys[k] = cell(x, ox) << 42 | cell(y, oy) << 21 | cell(z, oz);
  }
  for (std::size_t k = 0; k < count; ++k) {
    const std::uint64_t h = hash_key(keys[k]) >> filter_shift;
    pass[k] = static_cast<std::uint8_t>((filter[h >> 6] >> (h & 63) & 1) & usable[k]);
  }
}

// The grid of one round: cells of side 2r from `origin`; the 8 cells around each sample, each with
// the list of samples it is near.
class MarkedCells {
 public:
  MarkedCells(Vec3f origin, double r, std::span<const Vec3f> positions, std::span<const std::uint32_t> samples)
      : ox_(origin.x), oy_(origin.y), oz_(origin.z), inv_(1 / (2 * r)) {
    const std::size_t marks = 8 * samples.size();
    int table_bits = 4;
    while ((std::size_t{1} << table_bits) < 2 * marks) ++table_bits;
    table_shift_ = 64 - table_bits;
    keys_.assign(std::size_t{1} << table_bits, kEmptyKey);
    heads_.assign(keys_.size(), kNone);
    // 16 filter bits per marked cell (a 32 KiB bitmap for the default 2048 samples): about 6 % of
    // the unmarked cells pass the filter to the table.
    const int filter_bits = std::max(table_bits + 3, 9);
    filter_shift_ = 64 - filter_bits;
    filter_.assign((std::size_t{1} << filter_bits) / 64, 0);
    links_.reserve(marks);
    for (std::uint32_t q = 0; q < samples.size(); ++q) {
      const Vec3f p = positions[samples[q]];
      // The lower of the two cells per axis: the one that holds p - r.
      const std::int64_t cx = coord(p.x, ox_ + r), cy = coord(p.y, oy_ + r), cz = coord(p.z, oz_ + r);
      for (std::int64_t dz = 0; dz <= 1; ++dz)
        for (std::int64_t dy = 0; dy <= 1; ++dy)
          for (std::int64_t dx = 0; dx <= 1; ++dx) {
            const std::uint64_t key = pack(cx + dx, cy + dy, cz + dz);
            const std::size_t slot = find_slot(key);
            keys_[slot] = key;
            links_.push_back({q, heads_[slot]});
            heads_[slot] = static_cast<std::uint32_t>(links_.size() - 1);
            const std::uint64_t h = hash_key(key) >> filter_shift_;
            filter_[h >> 6] |= std::uint64_t{1} << (h & 63);
          }
    }
  }

  // Calls near(k, sample) for every usable point k of [0, count) of `p` (at most kFilterBlock) and
  // every sample whose 8 cells hold it: each point's cell key and the filter's test first, for the
  // whole block (filter_block, without a branch), then the table only for the points that pass.
  // Tested point by point, the filter was a branch that went either way at random for the few
  // percent of points in marked cells: estimate_point_spacing on the 10^6-point dragon took 5.2 ms,
  // now 4.2 ms (docs/performance.md).
  template <class Near>
  void for_samples_near_block(const Vec3f* p, std::size_t count, const Near& near) const {
    std::uint64_t keys[kFilterBlock];
    std::uint8_t pass[kFilterBlock];
    filter_block(p, count, ox_, oy_, oz_, inv_, filter_shift_, filter_.data(), keys, pass);
    for (std::size_t k = 0; k < count; ++k)
      if (pass[k]) for_samples_in_cell(keys[k], [&](std::uint32_t q) { near(k, q); });
  }

 private:
  static constexpr std::uint32_t kNone = ~std::uint32_t{0};
  template <class Near>
  void for_samples_in_cell(std::uint64_t key, const Near& near) const {
    const std::size_t slot = find_slot(key);
    if (keys_[slot] != key) return;
    for (std::uint32_t link = heads_[slot]; link != kNone; link = links_[link].next) near(links_[link].sample);
  }
  struct Link {
    std::uint32_t sample, next;
  };

  // The cell index plus kHalfRange, clamped to [0, 2 kHalfRange): non-negative before the
  // conversion, so truncation is the floor (std::floor is a library call on baseline x86-64, and
  // this runs three times per point).
  std::int64_t coord(float v, double o) const {
    const double c = std::min(std::max((double(v) - o) * inv_ + double(kHalfRange), 0.0), double(2 * kHalfRange - 1));
    return static_cast<std::int64_t>(c);
  }
  static std::uint64_t pack(std::int64_t x, std::int64_t y, std::int64_t z) {
    // A sample's neighbour cell may lie one past the clamp range; clamping it again only merges it
    // with the edge cell (which only adds candidates: every candidate's distance is measured).
    auto field = [](std::int64_t c) { return static_cast<std::uint64_t>(std::clamp<std::int64_t>(c, 0, 2 * kHalfRange - 1)); };
    return field(x) << 42 | field(y) << 21 | field(z);
  }
  std::size_t find_slot(std::uint64_t key) const {
    const std::size_t mask = keys_.size() - 1;
    std::size_t slot = static_cast<std::size_t>(hash_key(key) >> table_shift_);
    while (keys_[slot] != key && keys_[slot] != kEmptyKey) slot = (slot + 1) & mask;
    return slot;
  }

  double ox_, oy_, oz_, inv_;
  int table_shift_ = 0, filter_shift_ = 0;
  std::vector<std::uint64_t> keys_, filter_;
  std::vector<std::uint32_t> heads_;
  std::vector<Link> links_;
};

// Axis-aligned box, in double.
struct Box {
  double lo[3] = {kInfinity, kInfinity, kInfinity}, hi[3] = {-kInfinity, -kInfinity, -kInfinity};
  void add(Vec3f p) {
    const double c[3] = {p.x, p.y, p.z};
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], c[a]);
      hi[a] = std::max(hi[a], c[a]);
    }
  }
  void add(const Box& b) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], b.lo[a]);
      hi[a] = std::max(hi[a], b.hi[a]);
    }
  }
  double side(int a) const { return hi[a] >= lo[a] ? hi[a] - lo[a] : 0; }
  double longest_side() const { return std::max({side(0), side(1), side(2)}); }
  double diagonal() const { return std::sqrt(side(0) * side(0) + side(1) * side(1) + side(2) * side(2)); }
};

// The box of the usable points of [p, p + count), in float without a select (the loop vectorises)
// and then widened: float to double is exact and keeps the order, so it is the box that adding them
// one by one in double gives (x + 0 turns a -0 into +0, which changes no side of the box). Empty
// (lo > hi) without a usable point.
Box usable_bounds(const Vec3f* p, std::size_t count) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  float lo_x = kInf, lo_y = kInf, lo_z = kInf, hi_x = -kInf, hi_y = -kInf, hi_z = -kInf;
  for (std::size_t k = 0; k < count; ++k) {
    // An unusable point's coordinates made NaN (finite is 0 for a usable point, NaN otherwise),
    // which std::min and std::max then pass over: their comparison with a NaN is false.
    const float x = p[k].x, y = p[k].y, z = p[k].z;
    const float finite = (x - x) + (y - y) + (z - z);
    const float ux = x + finite, uy = y + finite, uz = z + finite;
    lo_x = std::min(lo_x, ux);
    lo_y = std::min(lo_y, uy);
    lo_z = std::min(lo_z, uz);
    hi_x = std::max(hi_x, ux);
    hi_y = std::max(hi_y, uy);
    hi_z = std::max(hi_z, uz);
  }
  Box b;
  b.lo[0] = lo_x, b.lo[1] = lo_y, b.lo[2] = lo_z;
  b.hi[0] = hi_x, b.hi[1] = hi_y, b.hi[2] = hi_z;
  return b;
}

double distance(Vec3f a, Vec3f b) {
  const double dx = double(a.x) - b.x, dy = double(a.y) - b.y, dz = double(a.z) - b.z;
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

// A first search radius: the samples' own median nearest-neighbour distance, scaled from the
// sample's density to the cloud's as on a surface (spacing ~ 1 / sqrt(density)), times 1.5 so
// that a regular grid resolves in the first round. A volume-filling cloud starts too small and
// grows a round or two; a curve starts too large and only measures more candidates.
double initial_radius(std::span<const Vec3f> positions, std::span<const std::uint32_t> samples, std::size_t n) {
  // Only a start, so float squared distances in a loop the compiler vectorises.
  const std::size_t k = std::min<std::size_t>(samples.size(), 512);
  std::vector<float> x(k), y(k), z(k);
  for (std::size_t a = 0; a < k; ++a) {
    const Vec3f p = positions[samples[a]];
    x[a] = p.x, y[a] = p.y, z[a] = p.z;
  }
  std::vector<double> nearest;
  nearest.reserve(k);
  constexpr float kNone = std::numeric_limits<float>::infinity();
  for (std::size_t a = 0; a < k; ++a) {
    float best = kNone;
    for (std::size_t b = 0; b < k; ++b) {
      const float dx = x[b] - x[a], dy = y[b] - y[a], dz = z[b] - z[a];
      const float d2 = dx * dx + dy * dy + dz * dz;
      best = d2 > 0 && d2 < best ? d2 : best;
    }
    if (best < kNone) nearest.push_back(std::sqrt(double(best)));
  }
  if (nearest.empty()) return 0;
  std::nth_element(nearest.begin(), nearest.begin() + static_cast<std::ptrdiff_t>(nearest.size() / 2), nearest.end());
  return 1.5 * nearest[nearest.size() / 2] * std::sqrt(double(k) / double(n));
}

}  // namespace

double estimate_point_spacing(std::span<const Vec3f> positions, std::size_t samples, std::uint64_t seed, int threads) {
  const std::size_t n = positions.size();
  if (n < 2 || samples == 0) return 0;
  // The sample: `samples` draws with replacement (every point when that is all of them); unusable
  // points (NaN or infinite coordinates, PointCloud) have no neighbour and are left out.
  std::vector<std::uint32_t> sample;
  sample.reserve(std::min(samples, n));
  detail::draw_spacing_samples(n, samples, seed, [&](std::uint64_t i) {
    if (is_usable_position(positions[i])) sample.push_back(static_cast<std::uint32_t>(i));
  });
  if (sample.empty()) return 0;
  Box sample_box;
  for (std::uint32_t i : sample) sample_box.add(positions[i]);
  const double sample_extent = sample_box.longest_side();

  double r = initial_radius(positions, sample, n);
  double cloud_extent = -1;  // measured in the first pass, when needed
  std::vector<double> best(sample.size(), kInfinity);
  for (int round = 0;; ++round) {
    if (!(r > 0) || !std::isfinite(r)) {
      // Every sample point coincides with the others: start from the cloud's extent instead.
      if (cloud_extent < 0) {
        Box box;
        for (Vec3f p : positions)
          if (is_usable_position(p)) box.add(p);
        cloud_extent = box.diagonal();
      }
      r = cloud_extent / std::sqrt(double(n));
      if (!(r > 0) || !std::isfinite(r)) return 0;  // all usable points at one spot
    }
    r = std::max(r, sample_extent / kSampleRangeCells);
    const MarkedCells cells(positions[sample[0]], r, positions, sample);
    const bool measure_extent = cloud_extent < 0;
    Box box;
    // Ranges of the points in parallel, each with its own nearest distances and box, merged
    // after: minima and bounds do not depend on the order, so neither does the answer.
    std::mutex merge;
    parallel_ranges(n, threads, kGrain, [&](std::size_t begin, std::size_t end) {
      std::vector<double> found(sample.size(), kInfinity);
      Box seen;
      for (std::size_t j0 = begin; j0 < end; j0 += kFilterBlock) {
        const std::size_t count = std::min(kFilterBlock, end - j0);
        if (measure_extent) seen.add(usable_bounds(positions.data() + j0, count));
        cells.for_samples_near_block(positions.data() + j0, count, [&](std::size_t k, std::uint32_t q) {
          const double d = distance(positions[j0 + k], positions[sample[q]]);
          if (d > 0 && d < found[q]) found[q] = d;
        });
      }
      const std::lock_guard<std::mutex> lock(merge);
      for (std::size_t q = 0; q < found.size(); ++q) best[q] = std::min(best[q], found[q]);
      box.add(seen);
    });
    if (measure_extent) cloud_extent = box.diagonal();

    const auto exact = static_cast<std::size_t>(
        std::count_if(best.begin(), best.end(), [&](double d) { return d * kExactMargin <= r; }));
    // Cells wider than the cloud hold every point near every sample: nothing is left to find.
    const bool everything_seen = r > cloud_extent;
    if (2 * exact > sample.size() || everything_seen) {
      // A sample point has no neighbour at a distance only when every usable point lies on it; then
      // no sample has one, and there is no spacing.
      std::nth_element(best.begin(), best.begin() + static_cast<std::ptrdiff_t>(best.size() / 2), best.end());
      const double median = best[best.size() / 2];
      return std::isfinite(median) ? median : 0;
    }
    r *= 4;
  }
}

namespace detail {

SampledSurface sample_surface(std::span<const Vec3f> positions, std::span<const Vec3f> normals, double spacing,
                              int threads, bool density) {
  SampledSurface out;
  const std::size_t n = positions.size();
  if (n < 2 || !(spacing > 0) || !std::isfinite(spacing)) return out;
  const bool offsets_wanted = normals.size() == n;
  if (!density && !offsets_wanted) return out;
  std::vector<std::uint32_t> sample;
  detail::draw_spacing_samples(n, kSparseAreaSamples, kSpacingSeed, [&](std::uint64_t i) {
    if (is_usable_position(positions[i])) sample.push_back(static_cast<std::uint32_t>(i));
  });
  if (sample.size() < 20) return out;
  Box sample_box;
  for (std::uint32_t i : sample) sample_box.add(positions[i]);
  // The sample's unit normals, zero where a point has none (it measures no offsets).
  std::vector<Vec3f> unit(offsets_wanted ? sample.size() : 0);
  for (std::size_t q = 0; q < unit.size(); ++q)
    unit[q] = is_usable_normal(normals[sample[q]]) ? normalize(normals[sample[q]]) : Vec3f{};
  // Large clouds count every stride-th point in a neighbourhood sqrt(stride) times as wide: the
  // same counts, a pass a stride-th as long. The offsets keep their radius (a wider one would
  // take in the surface's bend): fewer of them, still hundreds.
  const std::size_t stride = std::clamp<std::size_t>(n / kSparseAreaPointsPerPass, 1, kSparseAreaMaxStride);
  const double offset_r = kOffsetRadiusSpacings * spacing;
  // Without the density, the cells need only reach the offsets' radius: a cell of the density's
  // radius (12 sqrt(stride) spacings) holds thousands of the points each sample's 8 cells mark,
  // one of the offsets' a few, so most points are dismissed by the cells' filter and the pass on
  // 10^6 points takes a fraction of the time (docs/performance.md). The same points lie within
  // offset_r of the same samples, so the offsets' median is the same.
  const double reach = density ? kDensityRadiusSpacings * std::sqrt(static_cast<double>(stride)) : kOffsetRadiusSpacings;
  const double r = std::max(reach * spacing, sample_box.longest_side() / kSampleRangeCells);
  const MarkedCells cells(positions[sample[0]], r, positions, sample);
  std::vector<std::uint32_t> count(sample.size(), 0);
  // The offsets, in spacings, pooled over every sample: their median does not depend on which
  // range found which, so neither on the threads.
  std::vector<float> offsets;
  std::mutex merge;
  const std::size_t counted = (n + stride - 1) / stride;
  parallel_ranges(counted, threads, kGrain / stride, [&](std::size_t begin, std::size_t end) {
    std::vector<std::uint32_t> found(sample.size(), 0);
    std::vector<float> off;
    Vec3f block[kFilterBlock];
    for (std::size_t t0 = begin; t0 < end; t0 += kFilterBlock) {
      const std::size_t in_block = std::min(kFilterBlock, end - t0);
      for (std::size_t k = 0; k < in_block; ++k) block[k] = positions[(t0 + k) * stride];
      cells.for_samples_near_block(block, in_block, [&](std::size_t k, std::uint32_t q) {
        const Vec3f p = block[k];
        const Vec3f s = positions[sample[q]];
        const double apart = distance(p, s);
        if (density) found[q] += apart <= r ? 1 : 0;
        if (offsets_wanted && apart > 0 && apart <= offset_r && unit[q] != Vec3f{}) {
          const double along = (double(p.x) - s.x) * unit[q].x + (double(p.y) - s.y) * unit[q].y +
                               (double(p.z) - s.z) * unit[q].z;
          off.push_back(static_cast<float>(std::abs(along) / spacing));
        }
      });
    }
    const std::lock_guard<std::mutex> lock(merge);
    for (std::size_t q = 0; q < found.size(); ++q) count[q] += found[q];
    offsets.insert(offsets.end(), off.begin(), off.end());
  });
  if (density) out.sparse_area = sparse_area_of(count);
  if (offsets.size() >= kMinOffsets) {
    const auto middle = offsets.begin() + static_cast<std::ptrdiff_t>(offsets.size() / 2);
    std::nth_element(offsets.begin(), middle, offsets.end());
    out.tangent_offset = *middle;
  }
  return out;
}

double sampled_sparse_area(std::span<const Vec3f> positions, double spacing, int threads) {
  return sample_surface(positions, {}, spacing, threads, true).sparse_area;
}

}  // namespace detail
}  // namespace pointvis
