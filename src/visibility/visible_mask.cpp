// The fast path (visibility.h, compute_visible_mask): compute_visibility's mask in a few fused,
// multi-threaded passes over the points, touching only the pixels the points land on.
//
// Passes, each split over the threads by point ranges, with a barrier between them:
//   1. project + cull + back points; atomic min of the (depth | index) key of the point's pixel;
//      surface mode: atomic min of the point's disk into `front`.
//   2. per point: is it its pixel's winner? For winners, the window test over the keys around
//      the pixel (the paper's 3x3 window by default).
//   3. surface mode: the inserted point's depth for each hidden winner pixel (fill_gaps's rule).
//   4. surface mode: each candidate against the front surface of its pixel.
// then the pixels written are reset, so the scratch is ready for the next view without clearing
// whole images. The keys are 64-bit (depth bits << 32 | index): min over them is the nearest point
// with ties to the lower index, whatever the order the threads run in, so the result is
// deterministic. Every rule here is the one compute_visibility applies (the shared pieces live in
// surface_rule.h, splat_depth.h and camera.h), and the tests compare the two masks entry by entry.
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "depth_key.h"
#include "parallel_for.h"
#include "splat_depth.h"
#include "surface_rule.h"
#include "pointvis/error.h"
#include "pointvis/visibility.h"

namespace pointvis {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

constexpr float kInf = std::numeric_limits<float>::infinity();
// Points per range handed to a thread: enough that scheduling costs nothing next to the work,
// few enough that two threads share a 100k-point view evenly.
constexpr std::size_t kGrain = 8192;
constexpr std::size_t kPrefetchAhead = 16;
// Pass 2 visits pixels instead of points when the written rectangle has at most this many pixels
// per candidate point (measured: bench/visible_mask_bench.cpp, docs/performance.md).
constexpr double kSweepPixelsPerPoint = 8;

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

// The per-pixel buffers are read at random (a window spans three rows, each a page or more apart),
// so with 4 KiB pages most reads of a large image miss the TLB. Asking for transparent huge pages
// before the first touch removes most of those misses. Linux only; elsewhere, and where the
// kernel says no, this does nothing and the buffers work the same.
template <class T>
void fill_huge(std::vector<T>& v, std::size_t n, T value) {
  v.clear();
  v.shrink_to_fit();
  v.reserve(n);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const auto begin = reinterpret_cast<std::uintptr_t>(v.data());
  const std::uintptr_t end = begin + n * sizeof(T);
  const std::uintptr_t lo = (begin + kHuge - 1) & ~(kHuge - 1), hi = end & ~(kHuge - 1);
  if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#endif
  v.assign(n, value);
}

void prepare_scratch(VisibilityScratch& s, int width, int height, std::size_t points, bool surface) {
  const auto pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  if (s.width != width || s.height != height || s.keys.size() != pixels) {
    s.width = width;
    s.height = height;
    fill_huge(s.keys, pixels, kEmptyDepthKey);
    s.front.clear();
    s.hidden.clear();
  }
  if (surface && s.front.size() != pixels) {
    fill_huge(s.front, pixels, kInf);
    fill_huge(s.hidden, pixels, std::uint8_t{0});
  }
  if (s.pixel.size() < points) {
    fill_huge(s.pixel, points, std::uint32_t{0});
    fill_huge(s.depth, points, 0.0f);
  }
}

struct View {
  const Camera& camera;
  const PointsView& points;
  const VisibilitySettings& settings;
  std::span<std::uint8_t> visible;
  VisibilityScratch& s;
  Counters& counts;
  ProjectionMatrix P;
  int w, h;
  bool surface, window, back;
  double spacing;      // surface mode: point spacing; 0 = no splat
  float splat_radius;  // world units
  float f;
  bool ortho;
};

// Pass 1, in blocks: project a block of points first and prefetch the keys they will update,
// then update them, so that the cache misses of the scattered updates overlap.
constexpr std::size_t kBlock = 128;

template <bool Shared>
void project_points(const View& v, std::size_t begin, std::size_t end) {
  const TowardsCamera towards = towards_camera(v.camera);
  std::size_t outside = 0, back = 0, candidates = 0;
  int ry0 = std::numeric_limits<int>::max(), ry1 = -1, rx0 = std::numeric_limits<int>::max(), rx1 = -1;
  std::uint64_t* keys = v.s.keys.data();
  float* front = v.s.front.data();
  std::uint32_t* pixels = v.s.pixel.data();
  float* depths = v.s.depth.data();
  const bool depth_stage = v.settings.stages.depth;
  float block_u[kBlock], block_v[kBlock];
  for (std::size_t b0 = begin; b0 < end; b0 += kBlock) {
    const std::size_t b1 = std::min(end, b0 + kBlock);
    for (std::size_t i = b0; i < b1; ++i) {
      const Vec3f p = v.points.positions[i];
      float x, y, z;
      std::uint32_t pixel = kNoPoint;
      v.visible[i] = 0;
      if (!project_image(v.P, p, x, y, z) || !image_to_pixel(x, y, v.w, v.h, pixel)) {
        pixels[i] = kNoPoint;
        ++outside;
        continue;
      }
      if (v.back && dot(towards(p), v.points.normals[i]) < 0) {
        pixels[i] = kNoPoint;
        ++back;
        continue;
      }
      pixels[i] = pixel;
      depths[i] = z;
      block_u[i - b0] = x;
      block_v[i - b0] = y;
      ++candidates;
      __builtin_prefetch(keys + pixel, 1);
    }
    for (std::size_t i = b0; i < b1; ++i) {
      const std::uint32_t pixel = pixels[i];
      if (pixel == kNoPoint) continue;
      const float z = depths[i];
      if (depth_stage) store_min<Shared>(keys[pixel], make_depth_key(z, static_cast<std::uint32_t>(i)));
      const int px = static_cast<int>(pixel % static_cast<std::uint32_t>(v.w)), py = static_cast<int>(pixel / static_cast<std::uint32_t>(v.w));
      ry0 = std::min(ry0, py);
      ry1 = std::max(ry1, py);
      rx0 = std::min(rx0, px);
      rx1 = std::max(rx1, px);
      if (v.surface && v.spacing > 0) {
        DiskRows rows{};
        const bool hit = splat_disk(block_u[i - b0], block_v[i - b0], z, v.splat_radius, v.f, v.ortho, v.w, v.h, [&](int cx, int cy) {
          store_min<Shared>(front[static_cast<std::size_t>(cy) * static_cast<std::size_t>(v.w) + static_cast<std::size_t>(cx)], z);
        }, &rows);
        if (hit) {
          ry0 = std::min(ry0, rows.y0);
          ry1 = std::max(ry1, rows.y1);
          rx0 = std::min(rx0, rows.x0);
          rx1 = std::max(rx1, rows.x1);
        }
      }
    }
  }
  v.counts.outside += outside;
  v.counts.back += back;
  v.counts.candidates += candidates;
  if (ry1 >= 0) v.counts.grow_rect(ry0, ry1, rx0, rx1);
}

// The window rule of window_hidden_pixels (visibility.h) at pixel (x, y) holding depth d.
inline bool window_rule(std::uint32_t lo, std::uint32_t hi, bool any_empty, float d, const WindowFilterSettings& ws) {
  const double mx = std::bit_cast<float>(hi);
  const double mn = ws.empty_pixels_as_zero && any_empty ? 0.0 : static_cast<double>(std::bit_cast<float>(lo));
  const double meandep = 0.5 * (mx + mn);
  return d > meandep && (mx - mn) > d * (1.0 / ws.k);
}

inline bool window_hides(const std::uint64_t* keys, int w, int h, int x, int y, float d, const WindowFilterSettings& ws) {
  const int r = ws.radius;
  std::uint32_t lo = ~0u, hi = 0;
  bool any_empty = false;
  if (r == 1 && x > 0 && y > 0 && x + 1 < w && y + 1 < h) {
    // The paper's 3x3 window away from the border, without branches: an empty key's high word
    // is all ones, above every depth, so it never wins the min, and is masked out of the max.
    const std::uint64_t* c = keys + static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
    const std::ptrdiff_t row = w;
    std::uint32_t empty = 0;
    for (const std::uint64_t* q : {c - row, c, c + row})
      for (int dx = -1; dx <= 1; ++dx) {
        const auto bits = static_cast<std::uint32_t>(q[dx] >> 32);
        const std::uint32_t is_empty = bits == ~0u ? ~0u : 0u;
        empty |= is_empty;
        lo = std::min(lo, bits);
        hi = std::max(hi, bits & ~is_empty);
      }
    return window_rule(lo, hi, empty != 0, d, ws);
  }
  for (int yy = std::max(0, y - r); yy <= std::min(h - 1, y + r); ++yy) {
    const std::uint64_t* row = keys + static_cast<std::size_t>(yy) * static_cast<std::size_t>(w);
    for (int xx = std::max(0, x - r); xx <= std::min(w - 1, x + r); ++xx) {
      const std::uint64_t key = row[xx];
      // Positive floats order like their bit patterns, so min and max run on the key's high word.
      const auto bits = static_cast<std::uint32_t>(key >> 32);
      if (key == kEmptyDepthKey) {
        any_empty = true;
      } else {
        lo = std::min(lo, bits);
        hi = std::max(hi, bits);
      }
    }
  }
  return window_rule(lo, hi, any_empty, d, ws);
}

// Pass 2: winners and the window test. In pixel mode this writes the final mask.
template <bool Shared>
void test_winners(const View& v, std::size_t begin, std::size_t end) {
  std::size_t depth_hidden = 0, window_hidden = 0, visible = 0;
  const std::uint64_t* keys = v.s.keys.data();
  const bool depth = v.settings.stages.depth;
  const std::size_t row = static_cast<std::size_t>(v.w);
  for (std::size_t i = begin; i < end; ++i) {
    // The keys around a pixel a few points ahead: the reads below are gathers over an image
    // larger than the cache, and their latency, not arithmetic, sets this pass's speed.
    if (i + kPrefetchAhead < end) {
      const std::uint32_t ahead = v.s.pixel[i + kPrefetchAhead];
      if (ahead != kNoPoint && ahead >= row && ahead + row < v.s.keys.size()) {
        __builtin_prefetch(keys + ahead - row);
        __builtin_prefetch(keys + ahead);
        __builtin_prefetch(keys + ahead + row);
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
      hidden = window_hides(keys, v.w, v.h, x, y, v.s.depth[i], v.settings.window);
    }
    window_hidden += hidden;
    v.visible[i] = !hidden;
    visible += !hidden;
    if (v.surface) {
      // Only the winner writes its pixel here, so plain stores are race-free.
      if (hidden)
        v.s.hidden[pixel] = 1;
      else
        v.s.front[pixel] = std::min(v.s.front[pixel], v.s.depth[i]);
    }
  }
  v.counts.depth_hidden += depth_hidden;
  v.counts.window_hidden += window_hidden;
  v.counts.visible += visible;
}

// Pass 2 as an image pass: the same test, visiting the pixels of the written rectangle row by
// row instead of the points. Its reads stream through memory, so it wins when the points are
// dense on screen; the per-point pass wins when they are few (compute_visible_mask picks).
void sweep_winners(const View& v, int x0, int x1, std::size_t row_begin, std::size_t row_end, int y0) {
  std::size_t winners = 0, window_hidden = 0, visible = 0;
  const std::uint64_t* keys = v.s.keys.data();
  for (std::size_t r = row_begin; r < row_end; ++r) {
    const int y = y0 + static_cast<int>(r);
    const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(v.w);
    for (int x = x0; x <= x1; ++x) {
      const std::size_t pixel = row + static_cast<std::size_t>(x);
      const std::uint64_t key = keys[pixel];
      if (key == kEmptyDepthKey) continue;
      ++winners;
      const float d = depth_of_key(key);
      const bool hidden = v.window && window_hides(keys, v.w, v.h, x, y, d, v.settings.window);
      window_hidden += hidden;
      v.visible[index_of_key(key)] = !hidden;
      visible += !hidden;
      if (v.surface) {
        if (hidden)
          v.s.hidden[pixel] = 1;
        else
          v.s.front[pixel] = std::min(v.s.front[pixel], d);
      }
    }
  }
  v.counts.winners += winners;
  v.counts.window_hidden += window_hidden;
  v.counts.visible += visible;
}

// Pass 3 (surface mode): the front surface of each hidden winner pixel is the inserted point that
// fill_gaps would put there (or -inf, hiding the pixel, when its window has no front point).
void insert_front_depths(const View& v, std::size_t begin, std::size_t end) {
  const std::uint64_t* keys = v.s.keys.data();
  const int r = v.settings.window.radius;
  for (std::size_t i = begin; i < end; ++i) {
    const std::uint32_t pixel = v.s.pixel[i];
    if (pixel == kNoPoint || !v.s.hidden[pixel] || index_of_key(keys[pixel]) != i) continue;
    const int x = static_cast<int>(pixel % static_cast<std::uint32_t>(v.w)), y = static_cast<int>(pixel / static_cast<std::uint32_t>(v.w));
    const int ylo = std::max(0, y - r), yhi = std::min(v.h - 1, y + r), xlo = std::max(0, x - r), xhi = std::min(v.w - 1, x + r);
    // fill_gaps's meandep: the window's extrema over occupied pixels, in float.
    float mn = kInf, mx = -kInf;
    for (int yy = ylo; yy <= yhi; ++yy)
      for (int xx = xlo; xx <= xhi; ++xx) {
        const std::uint64_t key = keys[static_cast<std::size_t>(yy) * static_cast<std::size_t>(v.w) + static_cast<std::size_t>(xx)];
        if (key == kEmptyDepthKey) continue;
        mn = std::min(mn, depth_of_key(key));
        mx = std::max(mx, depth_of_key(key));
      }
    const float meandep = 0.5f * (mx + mn);
    double depth_sum = 0;
    int front = 0;
    for (int yy = ylo; yy <= yhi; ++yy)
      for (int xx = xlo; xx <= xhi; ++xx) {
        const std::size_t q = static_cast<std::size_t>(yy) * static_cast<std::size_t>(v.w) + static_cast<std::size_t>(xx);
        const std::uint64_t key = keys[q];
        if (v.s.hidden[q] || key == kEmptyDepthKey || !(depth_of_key(key) < meandep)) continue;
        depth_sum += depth_of_key(key);
        ++front;
      }
    float inserted = -kInf;
    if (front > 0) {
      // The same float round trip as the inserted point's position in fill_gaps.
      const Vec3f pos = to_float(unproject(v.camera, x + 0.5, y + 0.5, depth_sum / front));
      inserted = static_cast<float>(to_camera(v.camera, to_double(pos)).z);
    }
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
    const bool winner = v.visible[i] != 0;
    const bool window_hidden = v.window && v.s.hidden[pixel] && index_of_key(v.s.keys[pixel]) == i;
    if (!window_hidden) {
      const float depth = v.s.depth[i];
      const double tol = tolerance(depth, v.points.positions[i], normals ? &v.points.normals[i] : nullptr);
      const bool seen = depth <= v.s.front[pixel] + tol;
      v.visible[i] = seen;
      visible += seen;
      added += seen && !winner;
      removed += !seen && winner;
    }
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
  const auto t_start = Clock::now();
  parallel_ranges(n, threads, kGrain, [&](std::size_t b, std::size_t e) { project_points<Shared>(v, b, e); });
  st.ms_depth = ms_since(t_start);

  auto t = Clock::now();
  const std::size_t candidates = v.counts.candidates;
  const bool rect = v.counts.y1.load() >= 0;
  const std::size_t rect_rows = rect ? static_cast<std::size_t>(v.counts.y1.load() - v.counts.y0.load() + 1) : 0;
  const std::size_t rect_cols = rect ? static_cast<std::size_t>(v.counts.x1.load() - v.counts.x0.load() + 1) : 0;
  using WinnerPass = VisibilitySettings::WinnerPass;
  const WinnerPass pass = v.settings.winner_pass;
  const bool sweep = pass == WinnerPass::pixels ||
                     (pass == WinnerPass::automatic &&
                      static_cast<double>(rect_rows * rect_cols) <= kSweepPixelsPerPoint * static_cast<double>(candidates));
  if (v.settings.stages.depth && sweep) {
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
    if (v.window) parallel_ranges(n, threads, kGrain, [&](std::size_t b, std::size_t e) { insert_front_depths(v, b, e); });
    v.counts.visible = 0;
    parallel_ranges(n, threads, kGrain, [&](std::size_t b, std::size_t e) { test_surface<Shared>(v, tolerance, b, e); });
    st.ms_surface = ms_since(t);
  }
  parallel_ranges(n, threads, kGrain, [&](std::size_t b, std::size_t e) { reset_pixels<Shared>(v, b, e); });
  if (v.surface && v.counts.y1.load() >= 0) {
    const int x0 = v.counts.x0.load(), x1 = v.counts.x1.load(), y0 = v.counts.y0.load();
    const auto rows = static_cast<std::size_t>(v.counts.y1.load() - y0 + 1);
    parallel_ranges(rows, threads, 64, [&](std::size_t b, std::size_t e) {
      for (std::size_t r = b; r < e; ++r) {
        float* row = v.s.front.data() + (static_cast<std::size_t>(y0) + r) * static_cast<std::size_t>(v.w);
        std::fill(row + x0, row + x1 + 1, kInf);
      }
    });
  }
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

VisibilityStats compute_visible_mask(const Camera& camera, const PointsView& points, const VisibilitySettings& s,
                                     std::span<std::uint8_t> visible, VisibilityScratch& scratch) {
  check_visibility_inputs(camera, points, s);
  if (visible.size() != points.size())
    throw_bad_argument("compute_visible_mask: " + std::to_string(visible.size()) + " mask entries for " +
                       std::to_string(points.size()) + " points");
  const bool surface = s.mode == VisibilityMode::surface;
  if (s.stages.window) {
    // The same checks (and messages) as the stages compute_visibility would run.
    if (!(std::isfinite(s.window.k) && s.window.k > 0))
      throw_bad_argument("window filter k = " + std::to_string(s.window.k) + " must be a positive number");
    if (s.window.radius < 1 || s.window.radius > 64)
      throw_bad_argument("window filter radius " + std::to_string(s.window.radius) + " is out of range; expected 1..64");
    if (surface && (s.fill.search_radius < 1 || s.fill.search_radius > 64))
      throw_bad_argument("fill search radius " + std::to_string(s.fill.search_radius) + " is out of range; expected 1..64");
  }
  prepare_scratch(scratch, camera.width, camera.height, points.size(), surface);
  Counters counts;
  const double spacing = surface ? spacing_for(s, points.positions) : 0.0;
  View v{camera,
         points,
         s,
         visible,
         scratch,
         counts,
         projection_matrix(camera),
         camera.width,
         camera.height,
         surface,
         s.stages.window,
         s.stages.back_points && points.has_normals(),
         spacing,
         static_cast<float>(kSurfaceSplatRadius * spacing),
         static_cast<float>(std::min(camera.fx, camera.fy)),
         camera.projection == Projection::orthographic};
  const int threads = resolved_threads(s.threads);
  return threads == 1 || points.size() <= kGrain ? run<false>(v, 1) : run<true>(v, s.threads);
}

}  // namespace pointvis
