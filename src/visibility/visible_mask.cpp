// The fast path (visibility.h, compute_visible_mask): compute_visibility's mask in a few fused,
// multi-threaded passes over the points, touching only the pixels the points land on.
//
// Passes, each split over the threads, with a barrier between them:
//   1. by point ranges: project + cull + back points in branch-free blocks, then the atomic min of
//      the (depth | index) key of each candidate's pixel; in surface mode with normals also the
//      block's splat slopes (splat_slopes, at SIMD width), and the block's disks (every
//      candidate's, and with estimated normals every back point's in view too: surface_rule.h,
//      splats_back_points) into a front image of the thread's own, merged into `front` by min
//      when the pass ends (on one thread that image is `front`).
//   1b. surface mode, where a front image per thread would cost too much memory
//       (splats_into_thread_fronts): the disks by bands of rows instead, into `front`, without atomics.
//   2. the window test of each pixel winner: by point ranges (each candidate checks whether it
//      won its pixel), or as an image pass over the rows of the rectangle the points landed in,
//      whichever the cloud's density on screen favours. Pixel mode's mask is final here.
//   3. surface mode, by points: the inserted point's depth for each hidden winner pixel (the
//      rule of fill_gaps).
//   4. surface mode, by points: each candidate against the front surface of its pixel, or past the
//      edge of a nearer splat (mask_rules.h).
// then the pixels written are reset, so the scratch is ready for the next view without clearing
// whole images. The keys are 64-bit (depth bits << 32 | index): min over them is the nearest point
// with ties to the lower index, whatever the order the threads run in, so the result is
// deterministic. Every rule here is the one compute_visibility applies (the shared pieces live in
// surface_rule.h, mask_rules.h, splat_depth.h and core/projection.h), and the tests compare the two
// masks entry by entry.
#include <algorithm>
#include <atomic>
#include <bit>
#include <memory>
#include <mutex>
#include <utility>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "core/elapsed_ms.h"
#include "core/prefault.h"
#include "core/projection.h"
#include "depth_key.h"
#include "core/parallel_for.h"
#include "project_block.h"
#include "scratch.h"
#include "splat_depth.h"
#include "surface_rule.h"
#include "window_extrema.h"
#include "mask_rules.h"
#include "pointvis/error.h"
#include "pointvis/visibility.h"

namespace pointvis {
namespace {

using Clock = std::chrono::steady_clock;

constexpr float kInf = std::numeric_limits<float>::infinity();
// Points per range handed to a thread: enough that scheduling costs nothing next to the work,
// few enough that two threads share a 100k-point view evenly.
constexpr std::size_t kGrain = 8192;
// Whether a view runs on the calling thread alone (plain stores, no TBB, pass 1 splatting into
// `front` itself): one thread asked for (resolved), or too few points for a second range.
bool on_one_thread(int resolved_threads, std::size_t points) { return runs_on_calling_thread(points, resolved_threads, kGrain); }
constexpr std::size_t kPrefetchAhead = 48;
// Pass 2 visits pixels instead of points when the cloud covers at most this many pixels per
// candidate point (taken as half the points, the other half being back points). Measured with
// bench/visible_mask_bench.cpp: at 1024^2 the per-point pass wins on the 100k-point dragon (~8
// pixels per candidate), the sweep on a million points (~1); docs/performance.md.
constexpr double kSweepPixelsPerPoint = 3;
// Pass 1b's bands: about this many points sampled for the rows to split at, and at least this
// many splatting ones per band to trust the sample.
constexpr std::size_t kBandSample = 2048;
constexpr std::size_t kBandSampleMin = 64;

// With one thread the plain loads and stores; with several, relaxed atomics (a CAS loop for min,
// taken only when the value would shrink, which after the first few points of a pixel is rare).
template <bool Shared, class T>
inline void store_min(T& slot, T value) {
  if constexpr (Shared) {
    std::atomic_ref<T> a(slot);
    T current = a.load(std::memory_order_relaxed);
    while (value < current && !a.compare_exchange_weak(current, value, std::memory_order_relaxed)) {
    }
  } else {
    if (value < slot) slot = value;
  }
}
template <bool Shared, class T>
inline void store(T& slot, T value) {
  if constexpr (Shared)
    std::atomic_ref<T>(slot).store(value, std::memory_order_relaxed);
  else
    slot = value;
}

struct Counters {
  std::atomic<std::size_t> invalid{0}, without_normal{0};  // VisibilityStats::invalid_points, points_without_normal
  std::atomic<std::size_t> outside{0}, back{0}, candidates{0}, winners{0}, depth_hidden{0}, window_hidden{0}, added{0}, removed{0}, visible{0};
  std::atomic<int> y0{std::numeric_limits<int>::max()}, y1{-1}, x0{std::numeric_limits<int>::max()}, x1{-1};
  void grow_rect(int ylo, int yhi, int xlo, int xhi) {
    auto lower = [](std::atomic<int>& a, int v) {
      int c = a.load();
      while (v < c && !a.compare_exchange_weak(c, v)) {
      }
    };
    auto raise = [](std::atomic<int>& a, int v) {
      int c = a.load();
      while (v > c && !a.compare_exchange_weak(c, v)) {
      }
    };
    lower(y0, ylo);
    raise(y1, yhi);
    lower(x0, xlo);
    raise(x1, xhi);
  }
};

// Roughly how many pixels the points cover: the screen rectangle of an evenly strided sample of
// them (the whole image when a sample point is behind the camera). It only picks the faster of
// two passes that give the same answer, so an estimate is enough, and a bounding box of every
// point would cost as much as a small view.
std::size_t screen_area_estimate(const Camera& camera, std::span<const Vec3f> positions) {
  const std::size_t all = static_cast<std::size_t>(camera.width) * static_cast<std::size_t>(camera.height);
  if (positions.empty()) return all;
  const detail::ProjectionMatrix P = detail::projection_matrix(camera);
  constexpr std::size_t kSamples = 1024;
  const std::size_t step = std::max<std::size_t>(1, positions.size() / kSamples);
  float u0 = std::numeric_limits<float>::infinity(), u1 = -u0, v0 = u0, v1 = -u0;
  for (std::size_t i = 0; i < positions.size(); i += step) {
    float u, v, z;
    if (!detail::project_image(P, positions[i], u, v, z)) return all;
    u0 = std::min(u0, u);
    u1 = std::max(u1, u);
    v0 = std::min(v0, v);
    v1 = std::max(v1, v);
  }
  const auto clamp_w = [&](float x) { return std::clamp(static_cast<double>(x), 0.0, double(camera.width)); };
  const auto clamp_h = [&](float y) { return std::clamp(static_cast<double>(y), 0.0, double(camera.height)); };
  return static_cast<std::size_t>((clamp_w(u1) - clamp_w(u0) + 1) * (clamp_h(v1) - clamp_h(v0) + 1));
}

// Surface mode on `threads` > 1 threads: whether pass 1 splats, each thread into a front image of
// its own (View::thread_fronts), rather than pass 1b by bands of rows. Pass 1 splats each block
// while it is in cache and pass 1b's scans of every point go, but each thread past the first
// holds a whole image: taken where those images hold no more than the per-point arrays that
// pass 1b reads (image coordinates, and slopes with normals) or at most kThreadFrontsBytes.
// 10^6 dragon points at 1024^2 on 2 threads, surface mode: 12.6 ms, against 15.0 ms by bands
// (bench/visible_mask_bench.cpp, BM_VisibleMaskDragon1M and ...1MBands, one run); the 10^5-point
// dragon, whose larger disks make the splat itself the cost, 4.2 ms either way.
constexpr std::size_t kThreadFrontsBytes = std::size_t{32} << 20;
bool splats_into_thread_fronts(int width, int height, std::size_t points, int threads, bool slopes) {
  if (threads <= 1) return false;
  const std::size_t pixels = static_cast<std::size_t>(std::max(width, 0)) * static_cast<std::size_t>(std::max(height, 0));
  const std::size_t fronts = static_cast<std::size_t>(threads - 1) * pixels * sizeof(float);
  const std::size_t band_arrays = points * (slopes ? 4 : 2) * sizeof(float);
  return fronts <= std::max(band_arrays, kThreadFrontsBytes);
}

// a.resize_for_overwrite(n), and where that took fresh storage its pages faulted in on `threads`
// threads first (core/prefault.h): a fresh array's first touch is otherwise a one-thread fill, or
// pass 1's ranges, which interleave within each huge page.
template <class T>
void resize_prefaulted(detail::HugeArray<T>& a, std::size_t n, int threads) {
  const bool fresh = a.bytes_held() < n * sizeof(T);
  a.resize_for_overwrite(n);
  if (fresh) detail::prefault_for_writing({{a.data(), n * sizeof(T)}}, threads);
}
template <class T>
void assign_prefaulted(detail::HugeArray<T>& a, std::size_t n, T value, int threads) {
  resize_prefaulted(a, n, threads);
  std::fill(a.begin(), a.end(), value);
}

// `splat_pass`: pass 1b runs (View::splat_in_pass1 is false), reading each point's image
// coordinates, and with `slopes` its splat slope, from per-point arrays. `fronts`: the front
// images pass 1 splats into (1 on one thread, View::thread_fronts), or 0 when it does not splat.
void prepare_scratch(detail::ScratchBuffers& s, int width, int height, std::size_t points, bool surface, bool splat_pass,
                     bool slopes, std::size_t fronts, int threads) {
  const auto pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  if (s.width != width || s.height != height || s.keys.size() != pixels) {
    s.width = width;
    s.height = height;
    assign_prefaulted(s.keys, pixels, kEmptyDepthKey, threads);
    s.front.clear();
    s.hidden.clear();
    s.thread_fronts.clear();
  }
  if (surface && s.front.size() != pixels) {
    assign_prefaulted(s.front, pixels, kInf, threads);
    assign_prefaulted(s.hidden, pixels, std::uint8_t{0}, threads);
  }
  if (fronts > 1 && s.thread_fronts.size() < fronts - 1) {
    s.thread_fronts.resize(fronts - 1);
    for (detail::HugeArray<float>& f : s.thread_fronts)
      if (f.size() != pixels) assign_prefaulted(f, pixels, kInf, threads);
  }
  s.front_slots.clear();
  if (fronts > 0) s.front_slots.push_back(s.front.data());
  for (std::size_t t = 1; t < fronts; ++t) s.front_slots.push_back(s.thread_fronts[t - 1].data());
  resize_prefaulted(s.pixel, points, threads);
  resize_prefaulted(s.depth, points, threads);
  if (splat_pass) {
    resize_prefaulted(s.u, points, threads);
    resize_prefaulted(s.v, points, threads);
  }
  if (splat_pass && slopes) {
    resize_prefaulted(s.gu, points, threads);
    resize_prefaulted(s.gv, points, threads);
  }
}

struct View {
  const Camera& camera;
  const PointsView& points;
  const VisibilitySettings& settings;
  std::span<std::uint8_t> visible;
  detail::ScratchBuffers& s;
  Counters& counts;
  detail::ProjectionMatrix P;
  int w, h;
  bool surface, window, back;
  double spacing;      // surface mode: point spacing; 0 = no splat
  float splat_radius;  // world units
  float f;
  bool ortho;
  bool store_points = true;  // keep each point's pixel and depth for the per-point passes
  bool slopes = false;       // surface mode with normals and a splat: each point's splat_slope, in pass 1
  bool sweep = false;        // pass 2 by pixels (then the keys are reset by rectangle)
  // Surface mode: each block of pass 1 splats its points while their image coordinates and slopes
  // are in cache, instead of pass 1b reading them back from per-point arrays (which are then not
  // kept). With several threads each thread splats into a front image of its own
  // (`thread_fronts`, indexed by its slot in the arena; the first is s.front), merged by min when
  // pass 1 ends; where those images would cost more memory than splats_into_thread_fronts allows,
  // pass 1b's bands instead.
  bool splat_in_pass1 = false;
  // Disks more than 4 pixels wide run 8 lanes per row (splat_disk_rows<8>): only where the splat
  // loops run their AVX2 clone (splats_in_runs_of_8).
  bool wide_runs = false;
  bool splats_back = false;  // splats_back_points: back points in view splat too
  std::span<float* const> thread_fronts = {};
  std::mutex* gaps_mutex = nullptr;  // surface mode: guards s.gaps, which pass 2's ranges append to
};

// Pass 1, in blocks: project a block of points without branches (a loop the compiler
// vectorises), then update the keys of the block's pixels, so the projection runs at SIMD width
// and the cache misses of the scattered updates overlap.
constexpr std::size_t kBlock = 256;
static_assert(kBlock <= BlockDisks::kCapacity);

// project_image + image_to_pixel + the back-point test for points [b0, b1), in their arithmetic
// (the same float operations in the same order, so the same pixels and depths), written as
// selects. Returns the counts of points outside the view, of back points, and of the points the
// view cannot use (VisibilityStats::invalid_points, points_without_normal).
struct ProjectCounts {
  std::size_t outside = 0, back = 0, invalid = 0, without_normal = 0;
  // The rectangle of the candidates' pixels (x0 > x1 when there is none), from their image
  // coordinates per block: it took an integer division of each candidate's pixel index before.
  int x0 = std::numeric_limits<int>::max(), x1 = -1, y0 = std::numeric_limits<int>::max(), y1 = -1;
};
template <bool Distorted, bool Back, bool Ortho>
inline __attribute__((always_inline)) ProjectCounts project_view_block(const View& v, std::size_t b0, std::size_t b1,
                                                  std::uint32_t* __restrict block_pixel, float* __restrict block_depth,
                                                  float* __restrict block_u, float* __restrict block_v) {
  // Everything the loop reads is copied to locals first: its byte stores (the mask) may alias
  // anything, which would otherwise force a reload of every field per point and keep the loop
  // scalar.
  const ProjectionLocals l = projection_locals(v.P);
  const Vec3f* __restrict pos = v.points.positions.data();
  const Vec3f* __restrict nrm = v.points.normals.data();
  const TowardsCamera towards = towards_camera(v.camera);
  const Vec3f eye = towards.eye, constant = towards.constant;
  const int iw = v.w, ih = v.h;
  const float W = static_cast<float>(iw), H = static_cast<float>(ih);
  std::uint8_t* __restrict visible = v.visible.data();
  std::uint32_t outside = 0, back = 0, invalid = 0, without_normal = 0;
  for (std::size_t i = b0; i < b1; ++i) {
    const Vec3f p = pos[i];
    // An unusable point (a NaN or infinite coordinate, PointCloud) is never in view, and counted
    // apart from the points off the image: x - x is 0 exactly when x is finite.
    const bool usable = ((p.x - p.x) == 0) & ((p.y - p.y) == 0) & ((p.z - p.z) == 0);
    float z, u, vv;
    project_point<Distorted>(l, p, z, u, vv);
    const bool in_view = usable & (z > 0) & (u >= 0) & (vv >= 0) & (u < W) & (vv < H);
    bool is_back = false;
    if constexpr (Back) {
      const Vec3f n = nrm[i];
      is_back = faces_away<Ortho>(p, n, eye, constant);
      const bool has_normal = ((n.x - n.x) == 0) & ((n.y - n.y) == 0) & ((n.z - n.z) == 0) &
                              ((n.x != 0) | (n.y != 0) | (n.z != 0));
      without_normal += has_normal ? 0u : 1u;
    }
    const std::uint32_t pixel = clamped_pixel(in_view, u, vv, iw, ih);
    const bool candidate = in_view & !is_back;
    block_pixel[i - b0] = candidate ? pixel : kNoPoint;
    block_depth[i - b0] = z;
    // NaN off the view: the splat pass then tells a back point in view (which it splats) from a
    // point out of view, both without a pixel.
    block_u[i - b0] = in_view ? u : std::numeric_limits<float>::quiet_NaN();
    block_v[i - b0] = vv;
    outside += (in_view | !usable) ? 0u : 1u;
    invalid += usable ? 0u : 1u;
    back += in_view && is_back ? 1u : 0u;
    visible[i] = 0;
  }
  ProjectCounts counts{outside, back, invalid, without_normal};
  // The candidates' rectangle, in a loop of its own (in the loop above it kept the compiler from
  // vectorising), over the bit patterns of u and v: a candidate's are not negative (-0 at most,
  // whose pattern is below every other), and such floats order like their patterns as integers.
  // The clamped conversion to a column or row is monotone, so it is applied to the extremes only.
  constexpr std::int32_t kAbove = std::numeric_limits<std::int32_t>::max(), kBelow = std::numeric_limits<std::int32_t>::min();
  std::int32_t u0 = kAbove, u1 = kBelow, v0 = kAbove, v1 = kBelow;
  for (std::size_t k = 0; k < b1 - b0; ++k) {
    // As masks and memcpy: GCC 12 vectorises neither the selects nor std::bit_cast here.
    const std::int32_t candidate = block_pixel[k] != kNoPoint ? -1 : 0;
    std::int32_t ub, vb;
    std::memcpy(&ub, block_u + k, sizeof ub);
    std::memcpy(&vb, block_v + k, sizeof vb);
    const std::int32_t lo_u = (ub & candidate) | (kAbove & ~candidate), hi_u = (ub & candidate) | (kBelow & ~candidate);
    const std::int32_t lo_v = (vb & candidate) | (kAbove & ~candidate), hi_v = (vb & candidate) | (kBelow & ~candidate);
    u0 = lo_u < u0 ? lo_u : u0;
    u1 = hi_u > u1 ? hi_u : u1;
    v0 = lo_v < v0 ? lo_v : v0;
    v1 = hi_v > v1 ? hi_v : v1;
  }
  if (u0 != kAbove) {  // a candidate's pattern is a finite float's, below kAbove (a NaN's)
    clamped_column_row(true, std::bit_cast<float>(u0), std::bit_cast<float>(v0), iw, ih, counts.x0, counts.y0);
    clamped_column_row(true, std::bit_cast<float>(u1), std::bit_cast<float>(v1), iw, ih, counts.x1, counts.y1);
  }
  return counts;
}

// Compiled twice, for the x86-64 baseline and for AVX2 (chosen at load time by the CPU it runs
// on): the baseline has no 32-bit integer multiply in SIMD, which keeps the pixel index scalar.
// The float arithmetic is the same in both (no FMA contraction in ISO C++ mode), so are the results.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("avx2", "default")))
#endif
ProjectCounts project(const View& v, std::size_t b0, std::size_t b1, std::uint32_t* bp, float* bd, float* bu,
                      float* bv) {
  const bool ortho = v.camera.projection == Projection::orthographic;
  if (v.P.distorted) {
    if (!v.back) return project_view_block<true, false, false>(v, b0, b1, bp, bd, bu, bv);
    return ortho ? project_view_block<true, true, true>(v, b0, b1, bp, bd, bu, bv) : project_view_block<true, true, false>(v, b0, b1, bp, bd, bu, bv);
  }
  if (!v.back) return project_view_block<false, false, false>(v, b0, b1, bp, bd, bu, bv);
  return ortho ? project_view_block<false, true, true>(v, b0, b1, bp, bd, bu, bv) : project_view_block<false, true, false>(v, b0, b1, bp, bd, bu, bv);
}

// Each point's splat radius in world units for points [b0, b1) of a block, into radii (entry
// i - b0), as splat_point works it out.
void block_radii(const View& v, std::size_t b0, std::size_t b1, float* radii) {
  if (v.settings.point_spacings.empty())
    std::fill(radii, radii + (b1 - b0), v.splat_radius);
  else
    for (std::size_t i = b0; i < b1; ++i) radii[i - b0] = splat_radius_for(spacing_of(v.settings.point_spacings, v.spacing, i));
}

// Pass 1's splat slopes (splat_slopes) for points [b0, b1) of a block, into gu / gv (entry i - b0),
// from their radii (block_radii).
void block_slopes(const View& v, std::size_t b0, std::size_t b1, const std::uint32_t* bp, const float* bu, const float* bv,
                  const float* bd, const float* radii, float* gu, float* gv) {
  splat_slopes(v.P, v.ortho, v.f, v.points.positions.data() + b0, v.points.normals.data() + b0, bp,
               v.splats_back, bu, bv, bd, radii, b1 - b0, gu, gv);
}

// Whether a point splats: a candidate (it has a pixel), or with `splat_back` a back point in view
// (u is NaN off the view). Pass 1's block splat, pass 1b's bands and the bands' row sample.
inline bool splats(std::uint32_t pixel, float u, bool splat_back) { return pixel != kNoPoint || (splat_back && u == u); }

// The rows and columns a pass's splats wrote (empty while y1 < 0).
struct SplatRect {
  int y0 = std::numeric_limits<int>::max(), y1 = -1, x0 = std::numeric_limits<int>::max(), x1 = -1;
};

// Whether the splat loops (splat_block, splat_band) run their AVX2 clone, whose disks more than 4
// pixels wide then take 8 lanes per row instead of 4: the 100,250-point dragon at 1024^2 in surface
// mode, one thread, 6.2 -> 5.5 ms, at 2048^2 34.4 -> 25.0 ms (`pointvis_bench`, alternating;
// docs/performance.md); the 10^6-point dragon, whose disks are 3 pixels wide, the same. The x86-64
// baseline would break 8 lanes into scalar steps, so its clone keeps 4 (as the streamed pass, which
// is not cloned, does). The same depths either way (SplatDisk.RowsOf8LanesLeaveThePerPixelRulesDepths).
bool splats_in_runs_of_8() {
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__SANITIZE_ADDRESS__)
  return __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}

// Splats rows [y0, y1] of disk `d` at depth z into `front`, 8 lanes a row where the disk is more
// than 4 pixels wide and View::wide_runs allows, and grows `rect` by what it wrote: the tail of
// splat_point and splat_block.
inline __attribute__((always_inline)) void splat_rows(const View& v, float* front, const Disk& d, float z,
                                                      SplatSlope slope, int y0, int y1, SplatRect& rect) {
  rect.y0 = std::min(rect.y0, y0);
  rect.y1 = std::max(rect.y1, y1);
  rect.x0 = std::min(rect.x0, d.x0);
  rect.x1 = std::max(rect.x1, d.x1);
  if (v.wide_runs && d.x1 - d.x0 >= 4)
    splat_disk_rows<8>(front, static_cast<std::size_t>(v.w), d, z, slope, y0, y1);
  else
    splat_disk_rows<4>(front, static_cast<std::size_t>(v.w), d, z, slope, y0, y1);
}

// Splats the rows [band0, band1] of point i's disk into `front` (pass 1b; pass 1's splat_block
// works out a block's disks at once, block_disks) and grows `rect` by what it wrote. The caller
// passes the candidates, and with splat_back the back points in view (compute_visibility), whose u
// is NaN off the view, and drops the points too far from its band.
inline __attribute__((always_inline)) void splat_point(const View& v, float* front, std::size_t i, float u, float cv,
                                                       float z, float gu, float gv, int band0, int band1, SplatRect& rect) {
  Disk d;
  const float radius = v.settings.point_spacings.empty() ? v.splat_radius
                                                         : splat_radius_for(spacing_of(v.settings.point_spacings, v.spacing, i));
  if (!disk_of(u, cv, z, radius, v.f, v.ortho, v.w, v.h, d)) return;
  const int y0 = std::max(d.y0, band0), y1 = std::min(d.y1, band1);
  if (y0 > y1) return;
  splat_rows(v, front, d, z, v.slopes ? SplatSlope{gu, gv} : SplatSlope{}, y0, y1, rect);
}

// Pass 1's splat of one block (View::splat_in_pass1) into `front`, which only this thread writes:
// splat_point's disks over the whole image's rows, from block_disks.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("avx2", "default")))
#endif
void splat_block(const View& v, std::size_t b0, std::size_t b1, const std::uint32_t* bp, const float* bu, const float* bv,
                 const float* bd, const float* radii, const float* gu, const float* gv, float* front, SplatRect& rect) {
  BlockDisks disks;
  const std::size_t n = b1 - b0;
  block_disks(n, bp, v.splats_back, bu, bv, bd, radii, v.f, v.ortho, v.w, v.h, disks);
  for (std::size_t k = 0; k < n; ++k) {
    if (disks.splats[k] == 0) continue;
    const Disk d = block_disk(disks, k, bu[k], bv[k]);
    splat_rows(v, front, d, bd[k], v.slopes ? SplatSlope{gu[k], gv[k]} : SplatSlope{}, d.y0, d.y1, rect);
  }
}

// How many rows a block's candidates span before pass 1 prefetches their keys (project_points).
constexpr int kScatteredBlockRows = 32;

template <bool Shared>
void project_points(const View& v, std::size_t begin, std::size_t end) {
  ProjectCounts counted;
  std::size_t candidates = 0;
  int ry0 = std::numeric_limits<int>::max(), ry1 = -1, rx0 = std::numeric_limits<int>::max(), rx1 = -1;
  std::uint64_t* keys = v.s.keys.data();
  std::uint32_t* pixels = v.s.pixel.data();
  float* depths = v.s.depth.data();
  const bool depth_stage = v.settings.stages.depth;
  std::uint32_t block_pixel[kBlock];
  float block_depth[kBlock], block_u[kBlock], block_v[kBlock], block_gu[kBlock], block_gv[kBlock], block_radius[kBlock];
  SplatRect splat_rect;
  // This thread's front image: its slot in the arena is below resolved_threads (thread_slot).
  float* const front = v.splat_in_pass1 ? v.thread_fronts[Shared ? thread_slot() : 0] : nullptr;
  for (std::size_t b0 = begin; b0 < end; b0 += kBlock) {
    const std::size_t b1 = std::min(end, b0 + kBlock);
    const ProjectCounts block = project(v, b0, b1, block_pixel, block_depth, block_u, block_v);
    counted.outside += block.outside;
    counted.back += block.back;
    counted.invalid += block.invalid;
    counted.without_normal += block.without_normal;
    rx0 = std::min(rx0, block.x0);
    rx1 = std::max(rx1, block.x1);
    ry0 = std::min(ry0, block.y0);
    ry1 = std::max(ry1, block.y1);
    if (v.store_points) {
      std::copy(block_pixel, block_pixel + (b1 - b0), pixels + b0);
      std::copy(block_depth, block_depth + (b1 - b0), depths + b0);
    }
    if (!Shared && depth_stage) {
      // One thread: the min without a branch (whether a point's key is the smaller is a coin flip
      // for the branch predictor); candidates and back points come in runs in spatial order, so
      // that test stays a branch. 10^6 dragon points at 1024^2, pixel mode: 4.9-5.2 ms with both
      // branches, 4.29 ms with neither (a slot of its own for a point that is no candidate; 1.50
      // ms on the 10^5-point dragon), 4.23-4.25 ms like this (1.47 ms).
      for (std::size_t i = b0; i < b1; ++i) {
        const std::uint32_t pixel = block_pixel[i - b0];
        if (pixel == kNoPoint) continue;
        ++candidates;
        std::uint64_t& slot = keys[pixel];
        const std::uint64_t key = make_depth_key(block_depth[i - b0], static_cast<std::uint32_t>(i)), held = slot;
        slot = key < held ? key : held;
      }
    } else {
      // Several threads, and a block whose candidates lie far apart on screen (a cloud in file
      // order; in spatial order a block's points fall within a few rows): the block's key lines
      // are asked for first. A compare-and-swap is a locked instruction, which waits for the loads
      // and stores before it, so its cache misses came one after another.
      if (Shared && depth_stage && block.y1 - block.y0 > kScatteredBlockRows)
        for (std::size_t k = 0; k < b1 - b0; ++k)
          if (block_pixel[k] != kNoPoint) __builtin_prefetch(keys + block_pixel[k], 1);
      for (std::size_t i = b0; i < b1; ++i) {
        const std::uint32_t pixel = block_pixel[i - b0];
        if (pixel == kNoPoint) continue;
        ++candidates;
        if (depth_stage) store_min<Shared>(keys[pixel], make_depth_key(block_depth[i - b0], static_cast<std::uint32_t>(i)));
      }
    }
    if (v.splat_in_pass1) {
      // A block without candidates splats nothing, unless back points in view splat too: in
      // spatial order whole blocks face away or lie off the view.
      if (block.y1 < 0 && !v.splats_back) continue;
      block_radii(v, b0, b1, block_radius);
      if (v.slopes) block_slopes(v, b0, b1, block_pixel, block_u, block_v, block_depth, block_radius, block_gu, block_gv);
      splat_block(v, b0, b1, block_pixel, block_u, block_v, block_depth, block_radius, block_gu, block_gv, front, splat_rect);
      continue;
    }
    if (v.surface) {
      std::copy(block_u, block_u + (b1 - b0), v.s.u.data() + b0);
      std::copy(block_v, block_v + (b1 - b0), v.s.v.data() + b0);
    }
    if (v.slopes) {
      block_radii(v, b0, b1, block_radius);
      block_slopes(v, b0, b1, block_pixel, block_u, block_v, block_depth, block_radius, v.s.gu.data() + b0, v.s.gv.data() + b0);
    }
  }
  if (splat_rect.y1 >= 0) v.counts.grow_rect(splat_rect.y0, splat_rect.y1, splat_rect.x0, splat_rect.x1);
  v.counts.outside += counted.outside;
  v.counts.back += counted.back;
  v.counts.invalid += counted.invalid;
  v.counts.without_normal += counted.without_normal;
  v.counts.candidates += candidates;
  if (ry1 >= 0) v.counts.grow_rect(ry0, ry1, rx0, rx1);
}

// Pass 1b (surface mode): every candidate's disk into `front`. Split by bands of rows rather
// than by points: each thread owns its rows and clips every disk to them, so the min needs no
// atomics and each row runs as vectors (splat_disk_rows).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("avx2", "default")))
#endif
void splat_band(const View& v, std::size_t row_begin, std::size_t row_end) {
  const std::size_t n = v.points.size();
  const int band0 = static_cast<int>(row_begin), band1 = static_cast<int>(row_end) - 1;
  SplatRect rect;
  for (std::size_t i = 0; i < n; ++i) {
    if (!splats(v.s.pixel[i], v.s.u[i], v.splats_back)) continue;
    // No disk reaches more than 64 pixels (disk_of's clamp) beyond its centre: most points of
    // other bands are dismissed here, before anything else of theirs is read.
    const float cv = v.s.v[i];
    if (cv + 65.0f < static_cast<float>(band0) || cv - 65.0f > static_cast<float>(band1 + 1)) continue;
    // Pass 1 worked the slope out (block_slopes).
    splat_point(v, v.s.front.data(), i, v.s.u[i], cv, v.s.depth[i], v.slopes ? v.s.gu[i] : 0.0f, v.slopes ? v.s.gv[i] : 0.0f, band0, band1,
                rect);
  }
  if (rect.y1 >= 0) v.counts.grow_rect(rect.y0, rect.y1, rect.x0, rect.x1);
}

// Pass 2: winners and the window test. In pixel mode this writes the final mask.
// Appends a range's gap pixels to the view's list (pass 3 reads them).
void add_gaps(const View& v, const std::vector<std::uint32_t>& gaps) {
  if (gaps.empty()) return;
  std::lock_guard lock(*v.gaps_mutex);
  v.s.gaps.insert(v.s.gaps.end(), gaps.begin(), gaps.end());
}

template <bool Shared>
void test_winners(const View& v, std::size_t begin, std::size_t end) {
  std::size_t depth_hidden = 0, window_hidden = 0, visible = 0;
  std::vector<std::uint32_t> gaps;
  const std::uint64_t* keys = v.s.keys.data();
  const bool depth = v.settings.stages.depth;
  const std::size_t row = static_cast<std::size_t>(v.w), pixels = v.s.keys.size();
  const std::size_t ahead = kPrefetchAhead;
  const double inv_k = 1.0 / v.settings.window.k;
  for (std::size_t i = begin; i < end; ++i) {
    // The rows above and below a pixel some points ahead: a winner's window reads them, and
    // they lie a row's stride (8 KiB at 1024 wide) away, out of cache.
    if (i + ahead < end) {
      const std::uint32_t next = v.s.pixel[i + ahead];
      if (next != kNoPoint && next >= row + 1 && next + row + 1 < pixels) {
        __builtin_prefetch(keys + next - row - 1);
        __builtin_prefetch(keys + next + row - 1);
      }
    }
    const std::uint32_t pixel = v.s.pixel[i];
    if (pixel == kNoPoint) {
      v.visible[i] = 0;
      continue;
    }
    if (!depth) {
      v.visible[i] = 1;
      ++visible;
      continue;
    }
    const std::uint64_t key = keys[pixel];
    if (index_of_key(key) != i) {
      v.visible[i] = 0;
      ++depth_hidden;
      continue;
    }
    bool hidden = false;
    if (v.window) {
      const int x = static_cast<int>(pixel % static_cast<std::uint32_t>(v.w)), y = static_cast<int>(pixel / static_cast<std::uint32_t>(v.w));
      hidden = window_hides(keys, v.w, v.h, x, y, v.s.depth[i], v.settings.window, inv_k);
    }
    window_hidden += hidden;
    v.visible[i] = !hidden;
    visible += !hidden;
    if (v.surface) {
      // Only the winner writes its pixel here, so plain stores are race-free. A pixel beside a
      // silhouette keeps its winner as its front (mask_rules.h).
      const int x = static_cast<int>(pixel % static_cast<std::uint32_t>(v.w)), y = static_cast<int>(pixel / static_cast<std::uint32_t>(v.w));
      const bool gap = hidden && !window_beside_a_silhouette(keys, v.w, v.h, x, y, v.s.depth[i], v.settings.window);
      if (gap) {
        v.s.hidden[pixel] = kWindowGap;
        gaps.push_back(pixel);
      } else {
        v.s.front[pixel] = std::min(v.s.front[pixel], v.s.depth[i]);
      }
      if (hidden && !gap) v.s.hidden[pixel] = kWindowBesideSilhouette;
    }
  }
  add_gaps(v, gaps);
  v.counts.depth_hidden += depth_hidden;
  v.counts.window_hidden += window_hidden;
  v.counts.visible += visible;
}

// Pass 2 as an image pass: the same test, visiting the pixels of the written rectangle row by
// row instead of the points. Its reads stream through memory, so it wins when the points are
// dense on screen; the per-point pass wins when they are few (compute_visible_mask picks).
//
// The pixels are visited by for_each_winner_in_window (mask_rules.h), which decides the paper's
// 3 x 3 window a row at a time: on the 10^6-point dragon at 1024^2 this pass was about half of a
// pixel-mode view on one thread before (docs/performance.md).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("avx2", "default")))
#endif
void sweep_winners(const View& v, int x0, int x1, std::size_t row_begin, std::size_t row_end, int y0) {
  std::size_t winners = 0, window_hidden = 0, visible = 0;
  std::vector<std::uint32_t> gaps;
  const std::uint64_t* keys = v.s.keys.data();
  // What a winner's test decides, for the mask and in surface mode for its pixel's front.
  auto decide = [&](int x, int y, std::size_t pixel, std::uint64_t key, bool hidden) {
    ++winners;
    window_hidden += hidden;
    v.visible[index_of_key(key)] = !hidden;
    visible += !hidden;
    if (v.surface) {
      const float d = depth_of_key(key);
      const bool gap = hidden && !window_beside_a_silhouette(keys, v.w, v.h, x, y, d, v.settings.window);
      if (gap) {
        v.s.hidden[pixel] = kWindowGap;
        gaps.push_back(static_cast<std::uint32_t>(pixel));
      } else {
        v.s.front[pixel] = std::min(v.s.front[pixel], d);
      }
      if (hidden && !gap) v.s.hidden[pixel] = kWindowBesideSilhouette;
    }
  };
  for_each_winner_in_window(keys, v.w, v.h, x0, x1, y0 + static_cast<int>(row_begin), y0 + static_cast<int>(row_end) - 1,
                            v.window, v.settings.window, decide);
  add_gaps(v, gaps);
  v.counts.winners += winners;
  v.counts.window_hidden += window_hidden;
  v.counts.visible += visible;
}

// Pass 3 (surface mode): the front surface of each pixel whose winner stage 3 hid in a gap (pass 2
// listed them) is the inserted point that fill_gaps would put there (or -inf, hiding the pixel,
// when its window has no front point). Each pixel is listed once, and the depth reads only keys
// and flags, so the list's order does not matter.
void insert_front_depths(const View& v, std::size_t begin, std::size_t end) {
  const std::uint64_t* keys = v.s.keys.data();
  const int r = v.settings.window.radius;
  for (std::size_t k = begin; k < end; ++k) {
    const std::uint32_t pixel = v.s.gaps[k];
    const int x = static_cast<int>(pixel % static_cast<std::uint32_t>(v.w)), y = static_cast<int>(pixel / static_cast<std::uint32_t>(v.w));
    const float inserted = inserted_front_depth(v.camera, keys, v.s.hidden.data(), v.w, v.h, x, y, r);
    v.s.front[pixel] = std::min(inserted, v.s.front[pixel]);
  }
}

// Pass 4 (surface mode): the final mask, and the per-pixel entries reset.
template <bool Shared>
void test_surface(const View& v, const SurfaceTolerance& tolerance, std::size_t begin, std::size_t end) {
  std::size_t added = 0, removed = 0, visible = 0;
  const bool normals = v.points.has_normals();
  for (std::size_t i = begin; i < end; ++i) {
    const std::uint32_t pixel = v.s.pixel[i];
    if (pixel == kNoPoint) continue;
    // Every candidate, the winners stage 3 hid too (compute_visibility).
    const bool winner = v.visible[i] != 0;
    const float depth = v.s.depth[i];
    const auto winner_of = [&] {
      if (v.window && v.s.hidden[pixel] == kWindowGap) return PixelWinner{};
      const std::uint64_t key = v.s.keys[pixel];
      return pixel_winner(v.points, depth_of_key(key), index_of_key(key));
    };
    const bool seen = on_visible_surface(tolerance, depth, v.s.front.data(), v.w, v.h, pixel, winner_of, i,
                                         v.points.positions[i], normals ? &v.points.normals[i] : nullptr);
    v.visible[i] = seen;
    visible += seen;
    added += seen && !winner;
    removed += !seen && winner;
  }
  v.counts.added += added;
  v.counts.removed += removed;
  v.counts.visible += visible;
}

template <bool Shared>
void reset_pixels(const View& v, std::size_t begin, std::size_t end) {
  for (std::size_t i = begin; i < end; ++i) {
    const std::uint32_t pixel = v.s.pixel[i];
    if (pixel == kNoPoint) continue;
    store<Shared>(v.s.keys[pixel], kEmptyDepthKey);
    if (v.surface) store<Shared>(v.s.hidden[pixel], std::uint8_t{0});
  }
}

template <bool Shared>
VisibilityStats run(View& v, int threads) {
  VisibilityStats st;
  const std::size_t n = v.points.size();
  st.points_in = n;
  std::mutex gaps_mutex;
  v.gaps_mutex = &gaps_mutex;
  v.s.gaps.clear();
  const auto t_start = Clock::now();
  parallel_ranges(n, threads, kGrain, [&](std::size_t b, std::size_t e) { project_points<Shared>(v, b, e); });
  if (v.thread_fronts.size() > 1 && v.counts.y1.load() >= 0) {
    // The threads' fronts into the first, by min (which does not depend on which thread splatted
    // which disk), each left +inf again; every disk lies in the rectangle pass 1 grew.
    const int x0 = v.counts.x0.load(), x1 = v.counts.x1.load(), y0 = v.counts.y0.load();
    const auto rows = static_cast<std::size_t>(v.counts.y1.load() - y0 + 1);
    parallel_ranges(rows, threads, 16, [&](std::size_t b, std::size_t e) {
      for (std::size_t r = b; r < e; ++r) {
        const std::size_t row = (static_cast<std::size_t>(y0) + r) * static_cast<std::size_t>(v.w);
        float* into = v.thread_fronts[0] + row;
        for (std::size_t t = 1; t < v.thread_fronts.size(); ++t) {
          float* from = v.thread_fronts[t] + row;
          for (int x = x0; x <= x1; ++x) {
            into[x] = std::min(into[x], from[x]);
            from[x] = kInf;
          }
        }
      }
    });
  }
  st.ms_depth = ms_since(t_start);
  if (v.surface && v.spacing > 0 && !v.splat_in_pass1) {
    // One band per thread: each band scans every candidate, so more bands would cost more scans.
    // The bands split the rows at the quantiles of the splatting points' rows, from an even sample
    // of the points, so that each thread gets about as many disks: an even split of pass 1's
    // rectangle gave the 10^5-point dragon's two bands 1.35 and 1.82 ms, these 1.53-1.61 ms each
    // (the view 3.66-3.68 -> 3.48-3.52 ms, bench/visible_mask_bench.cpp). With too small a sample,
    // the rectangle's rows evenly. The first and last bands reach to the image's edges, for the
    // disks beyond the rectangle. Which band splats a disk's rows does not change the minimum.
    const auto t_splat = Clock::now();
    const auto bands = static_cast<std::size_t>(resolved_threads(threads));
    const bool any = v.counts.y1.load() >= 0;
    const std::size_t y0 = any ? static_cast<std::size_t>(v.counts.y0.load()) : 0;
    const std::size_t span = any ? static_cast<std::size_t>(v.counts.y1.load()) + 1 - y0 : static_cast<std::size_t>(v.h);
    std::vector<float>& rows = v.s.band_rows;
    rows.clear();
    const std::size_t step = std::max<std::size_t>(1, n / kBandSample);
    for (std::size_t i = step / 2; i < n; i += step)
      if (splats(v.s.pixel[i], v.s.u[i], v.splats_back)) rows.push_back(v.s.v[i]);
    const bool sampled = rows.size() >= kBandSampleMin * bands;
    // The inner boundaries, in order: each quantile selected within what lies above the last.
    std::vector<std::size_t>& starts = v.s.band_starts;
    starts.assign(bands + 1, 0);
    starts[bands] = static_cast<std::size_t>(v.h);
    for (std::size_t b = 1; b < bands; ++b) {
      if (!sampled) {
        starts[b] = y0 + span * b / bands;
        continue;
      }
      const auto at = rows.begin() + static_cast<std::ptrdiff_t>(rows.size() * b / bands);
      std::nth_element(rows.begin() + static_cast<std::ptrdiff_t>(rows.size() * (b - 1) / bands), at, rows.end());
      starts[b] = static_cast<std::size_t>(std::clamp(static_cast<int>(*at), 0, v.h));
    }
    parallel_ranges(bands, threads, 1, [&](std::size_t first, std::size_t last) {
      for (std::size_t b = first; b < last; ++b) splat_band(v, starts[b], starts[b + 1]);
    });
    st.ms_surface += ms_since(t_splat);
  }

  auto t = Clock::now();
  const std::size_t candidates = v.counts.candidates;
  const bool rect = v.counts.y1.load() >= 0;
  const std::size_t rect_rows = rect ? static_cast<std::size_t>(v.counts.y1.load() - v.counts.y0.load() + 1) : 0;
  if (v.sweep) {
    const int x0 = v.counts.x0.load(), x1 = v.counts.x1.load(), y0 = v.counts.y0.load();
    parallel_ranges(rect_rows, threads, 16, [&](std::size_t b, std::size_t e) { sweep_winners(v, x0, x1, b, e, y0); });
    v.counts.depth_hidden = candidates - v.counts.winners;
  } else {
    parallel_ranges(n, threads, kGrain, [&](std::size_t b, std::size_t e) { test_winners<Shared>(v, b, e); });
  }
  st.ms_window = ms_since(t);

  if (v.surface) {
    t = Clock::now();
    const SurfaceTolerance tolerance = surface_tolerance_rule(v.camera, v.settings, v.spacing);
    if (v.window)
      parallel_ranges(v.s.gaps.size(), threads, 256, [&](std::size_t b, std::size_t e) { insert_front_depths(v, b, e); });
    v.counts.visible = 0;
    parallel_ranges(n, threads, kGrain, [&](std::size_t b, std::size_t e) { test_surface<Shared>(v, tolerance, b, e); });
    st.ms_surface += ms_since(t);
  }
  // The keys (and in surface mode the stage-3 flags) are reset at each candidate's pixel, or, where
  // the rectangle holds fewer than twice as many pixels as there are candidates, row by row over
  // it: a fill of a row costs less than the scattered stores of as many points.
  const std::size_t rect_pixels = rect ? rect_rows * static_cast<std::size_t>(v.counts.x1.load() - v.counts.x0.load() + 1) : 0;
  const bool keys_by_rect = rect && (!v.store_points || rect_pixels < 2 * v.counts.candidates.load());
  if (v.store_points && !keys_by_rect)
    parallel_ranges(n, threads, kGrain, [&](std::size_t b, std::size_t e) { reset_pixels<Shared>(v, b, e); });
  if (rect && (v.surface || keys_by_rect)) {
    // Every pixel written lies in the rectangle; reset it row by row.
    const int x0 = v.counts.x0.load(), x1 = v.counts.x1.load(), y0 = v.counts.y0.load();
    parallel_ranges(rect_rows, threads, 64, [&](std::size_t b, std::size_t e) {
      for (std::size_t r = b; r < e; ++r) {
        const std::size_t row = (static_cast<std::size_t>(y0) + r) * static_cast<std::size_t>(v.w);
        if (v.surface) std::fill(v.s.front.data() + row + x0, v.s.front.data() + row + x1 + 1, kInf);
        if (keys_by_rect) {
          std::fill(v.s.keys.data() + row + x0, v.s.keys.data() + row + x1 + 1, kEmptyDepthKey);
          if (v.surface) std::fill(v.s.hidden.data() + row + x0, v.s.hidden.data() + row + x1 + 1, std::uint8_t{0});
        }
      }
    });
  }
  st.invalid_points = v.counts.invalid;
  st.points_without_normal = v.counts.without_normal;
  st.outside_view = v.counts.outside;
  st.back_points = v.counts.back;
  st.depth_hidden = v.counts.depth_hidden;
  st.window_hidden = v.counts.window_hidden;
  st.surface_added = v.counts.added;
  st.surface_removed = v.counts.removed;
  st.visible = v.counts.visible;
  st.ms_total = ms_since(t_start);
  return st;
}

}  // namespace

VisibilityStats compute_visible_mask(const Camera& world_camera, const PointsView& world_points,
                                     const VisibilitySettings& s, std::span<std::uint8_t> visible,
                                     VisibilityScratch& scratch) {
  // A camera in world coordinates meets positions relative to the cloud's origin here, once.
  const LocalFrame local = in_local_frame(world_camera, world_points);
  const Camera& camera = local.camera;
  const PointsView& points = local.points;
  check_visibility_inputs(camera, points, s);
  if (visible.size() != points.size())
    throw_bad_argument("compute_visible_mask: " + std::to_string(visible.size()) + " mask entries for " +
                       std::to_string(points.size()) + " points");
  const bool surface = s.mode == VisibilityMode::surface;
  if (s.stages.window) {
    // The checks of the stages compute_visibility would run.
    check_window_settings(s.window);
    if (surface) check_fill_settings(s.fill);
  }
  detail::ScratchBuffers& buffers = detail::buffers(scratch);
  // The invariant (every per-pixel entry empty between calls) holds unless a call threw half-way.
  if (buffers.in_use) buffers = detail::ScratchBuffers{};
  buffers.in_use = true;
  Counters counts;
  const double spacing = surface ? spacing_for(s, points.positions) : 0.0;
  const bool slopes = surface && spacing > 0 && points.has_normals();
  const int threads = resolved_threads(s.threads);
  const bool one_thread = on_one_thread(threads, points.size());
  using SplatPass = VisibilitySettings::SplatPass;
  const bool thread_fronts =
      !one_thread && (s.splat_pass == SplatPass::thread_fronts ||
                      (s.splat_pass == SplatPass::automatic &&
                       splats_into_thread_fronts(camera.width, camera.height, points.size(), threads, slopes)));
  const bool splat_in_pass1 = surface && spacing > 0 && (one_thread || thread_fronts);
  prepare_scratch(buffers, camera.width, camera.height, points.size(), surface, surface && spacing > 0 && !splat_in_pass1,
                  slopes, splat_in_pass1 ? (one_thread ? 1 : static_cast<std::size_t>(threads)) : 0, s.threads);
  View v{camera,
         points,
         s,
         visible,
         buffers,
         counts,
         detail::projection_matrix(camera),
         camera.width,
         camera.height,
         surface,
         s.stages.window,
         s.stages.back_points && points.has_normals(),
         spacing,
         splat_radius_for(spacing),
         static_cast<float>(std::min(camera.fx, camera.fy)),
         camera.projection == Projection::orthographic};
  using WinnerPass = VisibilitySettings::WinnerPass;
  v.sweep = s.stages.depth && (s.winner_pass == WinnerPass::pixels ||
                               (s.winner_pass == WinnerPass::automatic &&
                                static_cast<double>(screen_area_estimate(camera, points.positions)) <=
                                    kSweepPixelsPerPoint * 0.5 * static_cast<double>(points.size())));
  // Pixel mode with the sweep needs nothing per point after pass 1: skipping those writes saves
  // 8 bytes of memory traffic per point.
  v.store_points = surface || !v.sweep;
  v.slopes = slopes;
  v.splat_in_pass1 = splat_in_pass1;
  v.thread_fronts = buffers.front_slots;
  v.wide_runs = splats_in_runs_of_8();
  v.splats_back = splats_back_points(s, points.has_normals());
  const VisibilityStats stats = one_thread ? run<false>(v, 1) : run<true>(v, s.threads);
  buffers.in_use = false;
  return stats;
}

namespace detail {
ScratchBuffers& buffers(VisibilityScratch& scratch) {
  if (!scratch.buffers_) scratch.buffers_ = std::make_unique<ScratchBuffers>();
  return *scratch.buffers_;
}
}  // namespace detail

VisibilityScratch::VisibilityScratch() noexcept = default;
VisibilityScratch::~VisibilityScratch() = default;
VisibilityScratch::VisibilityScratch(VisibilityScratch&&) noexcept = default;
VisibilityScratch& VisibilityScratch::operator=(VisibilityScratch&&) noexcept = default;

std::size_t VisibilityScratch::bytes_held() const {
  if (!buffers_) return 0;
  const detail::ScratchBuffers& s = *buffers_;
  std::size_t fronts = 0;
  for (const detail::HugeArray<float>& f : s.thread_fronts) fronts += f.bytes_held();
  return s.keys.bytes_held() + s.front.bytes_held() + s.hidden.bytes_held() + s.pixel.bytes_held() +
         s.depth.bytes_held() + s.u.bytes_held() + s.v.bytes_held() + s.gu.bytes_held() + s.gv.bytes_held() + fronts +
         s.gaps.capacity() * sizeof(std::uint32_t) + s.band_rows.capacity() * sizeof(float) +
         s.band_starts.capacity() * sizeof(std::size_t) + s.front_slots.capacity() * sizeof(float*);
}

std::size_t VisibilityScratch::bytes_needed(int width, int height, std::size_t points, VisibilityMode mode, int threads) {
  // What prepare_scratch allocates, in surface mode for a cloud with normals (the most): on one
  // thread pass 1 splats into `front`; on several, into a front per thread or, past
  // splats_into_thread_fronts's limit, pass 1b reads image coordinates and slopes per point.
  const bool surface = mode == VisibilityMode::surface;
  const int resolved = resolved_threads(threads);
  const std::size_t pixels = static_cast<std::size_t>(std::max(width, 0)) * static_cast<std::size_t>(std::max(height, 0));
  const std::size_t per_pixel = sizeof(std::uint64_t) + (surface ? sizeof(float) + sizeof(std::uint8_t) : 0);
  std::size_t bytes = pixels * per_pixel + points * (sizeof(std::uint32_t) + sizeof(float));
  if (surface && !on_one_thread(resolved, points)) {
    if (splats_into_thread_fronts(width, height, points, resolved, true))
      bytes += static_cast<std::size_t>(resolved - 1) * pixels * sizeof(float);
    else
      bytes += points * 4 * sizeof(float);
  }
  return bytes;
}

}  // namespace pointvis
