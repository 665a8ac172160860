// Streamed visibility (include/pointvis/stream.h): two passes over the file per batch of views,
// with compute_visible_mask's rules (src/visibility/mask_rules.h and the headers it includes).
//
// Threads: a chunk's work is split into tasks of (view, slice of the chunk's points). With at
// least as many views as threads each view is one task, so its buffers are touched by one thread
// and plain stores do. With fewer views, each slice of a view has private per-pixel buffers for
// pass 1 (keys and splat), merged by min when the pass ends: no atomics, and no slice waits for
// another. Either way the min over keys and over splat depths does not depend on the order, so
// neither do the masks.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <future>
#include <limits>
#include <memory>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "core/elapsed_ms.h"
#include "pointvis/error.h"
#include "pointvis/stream.h"
#include "stream/chunk_pipeline.h"
#include "stream/stream_internal.h"
#include "visibility/depth_key.h"
#include "visibility/mask_rules.h"
#include "core/parallel_for.h"
#include "visibility/project_block.h"
#include "visibility/splat_depth.h"
#include "visibility/surface_rule.h"
#include "visibility/window_extrema.h"

namespace pointvis {
namespace {

using Clock = std::chrono::steady_clock;

constexpr float kInf = std::numeric_limits<float>::infinity();

// The per-pixel buffers are read at random (points in file order land anywhere), so with 4 KiB
// pages most accesses to a large image miss the TLB; transparent huge pages, asked for before
// the first touch, remove most of those misses (Linux; elsewhere this is a plain assign).
template <class T>
void assign_huge(std::vector<T>& v, std::size_t n, T value) {
  v.clear();
  v.shrink_to_fit();
  v.reserve(n);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const auto begin = reinterpret_cast<std::uintptr_t>(v.data());
  const std::uintptr_t lo = (begin + kHuge - 1) & ~(kHuge - 1), hi = (begin + n * sizeof(T)) & ~(kHuge - 1);
  if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#endif
  v.assign(n, value);
}

// One view of a batch: its camera folded for the loops, its per-pixel buffers and its counts.
struct ViewState {
  const Camera& camera;
  BlockProjection projection;
  int w, h;
  bool back;           // stage 1 runs (settings ask for it and the cloud has normals)
  bool splat;          // surface mode with a positive spacing
  float splat_radius;  // world units
  float f;
  bool ortho;
  SurfaceTolerance tolerance;
  detail::ProjectionMatrix P;  // for the splats' slopes
  std::vector<std::uint64_t> keys;  // (depth bits << 32) | point index; kEmptyDepthKey where empty
  std::vector<float> front;         // surface: the splat after pass 1, the front surface after the pixel pass
  std::vector<std::uint8_t> hidden; // 1 where stage 3 hid the pixel's winner
  // Pass 1 when several threads share the view: the keys and splat of slices 1, 2, ... (slice 0
  // writes `keys` and `front`), merged into those after the pass.
  std::vector<std::vector<std::uint64_t>> slice_keys;
  std::vector<std::vector<float>> slice_front;
  std::vector<std::uint8_t> decisions;  // pass 2: 0 or 1 per point of the chunk, in file order
  std::vector<std::uint8_t> bits;       // pass 2: the chunk's mask bytes
  std::atomic<std::uint64_t> outside{0}, back_points{0}, candidates{0}, depth_hidden{0}, window_hidden{0}, added{0},
      removed{0}, visible{0};

  ViewState(const Camera& c, const VisibilitySettings& s, bool has_normals, double spacing)
      : camera(c),
        projection(block_projection(c, s.stages.back_points && has_normals)),
        w(c.width),
        h(c.height),
        back(s.stages.back_points && has_normals),
        splat(s.mode == VisibilityMode::surface && spacing > 0),
        splat_radius(static_cast<float>(kSurfaceSplatRadius * spacing)),
        f(static_cast<float>(std::min(c.fx, c.fy))),
        ortho(c.projection == Projection::orthographic),
        tolerance(surface_tolerance_rule(c, s, spacing)),
        P(detail::projection_matrix(c)) {
    const std::size_t pixels = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    assign_huge(keys, pixels, kEmptyDepthKey);
    assign_huge(hidden, pixels, std::uint8_t{0});
    if (s.mode == VisibilityMode::surface) assign_huge(front, pixels, kInf);
    // Per-point thickness and spacing (VisibilitySettings::point_thickness, point_spacings) index a
    // cloud held in memory; a streamed one has none, so the cloud-wide rule applies.
    tolerance.thickness = {};
    tolerance.spacings = {};
  }
  // Private pass-1 buffers for `slices` - 1 more threads.
  void add_slices(std::size_t slices) {
    slice_keys.resize(slices - 1);
    slice_front.resize(front.empty() ? 0 : slices - 1);
    for (auto& k : slice_keys) assign_huge(k, keys.size(), kEmptyDepthKey);
    for (auto& buffer : slice_front) assign_huge(buffer, front.size(), kInf);
  }
  std::uint64_t* keys_of(std::size_t slice) { return slice == 0 ? keys.data() : slice_keys[slice - 1].data(); }
  float* front_of(std::size_t slice) {
    return front.empty() ? nullptr : slice == 0 ? front.data() : slice_front[slice - 1].data();
  }
  // The counts so far (points_in is the run's to set).
  VisibilityStats stats() const {
    return {.outside_view = outside, .back_points = back_points, .depth_hidden = depth_hidden,
            .window_hidden = window_hidden, .surface_added = added, .surface_removed = removed, .visible = visible};
  }
  void clear() {
    std::fill(keys.begin(), keys.end(), kEmptyDepthKey);
    std::fill(hidden.begin(), hidden.end(), std::uint8_t{0});
    std::fill(front.begin(), front.end(), kInf);
    for (auto& k : slice_keys) std::fill(k.begin(), k.end(), kEmptyDepthKey);
    for (auto& buffer : slice_front) std::fill(buffer.begin(), buffer.end(), kInf);
    for (auto* c : {&outside, &back_points, &candidates, &depth_hidden, &window_hidden, &added, &removed, &visible}) *c = 0;
  }
};

// Points are taken in blocks: the block is projected first, the pixels it lands on are prefetched,
// then its keys are updated, so that the cache misses of a block (points in file order land
// anywhere in the image) overlap instead of following one another.
constexpr std::size_t kBlock = 128;
static_assert(kBlock <= BlockDisks::kCapacity);

// Pass 1 over points [b, e) of a chunk for one view, into the per-pixel buffers `keys` and
// `front` (the view's own, or a slice's).
void project_range(ViewState& view, const VisibilitySettings& s, const PointChunk& chunk, std::size_t b, std::size_t e,
                   std::uint64_t* keys, float* front) {
  std::uint64_t outside = 0, back = 0, candidates = 0;
  const bool depth = s.stages.depth;
  std::uint32_t pixel[kBlock];
  // Zeroed once: project_block leaves the entries of points out of view as they were, and
  // block_disks reads every entry (the points that do not splat are masked out).
  float z[kBlock]{}, u[kBlock]{}, v[kBlock]{}, gu[kBlock], gv[kBlock], radii[kBlock];
  const Vec3f* normals = chunk.normals.empty() ? nullptr : chunk.normals.data();
  const bool slopes = view.splat && normals;
  if (view.splat) std::fill(radii, radii + kBlock, view.splat_radius);
  BlockDisks disks;
  for (std::size_t b0 = b; b0 < e; b0 += kBlock) {
    const std::size_t n = std::min(kBlock, e - b0);
    const BlockCounts counts =
        project_block(view.projection, chunk.positions.data() + b0, normals ? normals + b0 : nullptr, n, pixel, z, u, v);
    // Streamed runs never splat back points (surface_rule.h, splats_back_points).
    if (slopes)
      splat_slopes(view.P, view.ortho, view.f, chunk.positions.data() + b0, normals + b0, pixel, false, u, v, z, radii, n,
                   gu, gv);
    if (view.splat) block_disks(n, pixel, false, u, v, z, radii, view.f, view.ortho, view.w, view.h, disks);
    outside += counts.outside;
    back += counts.back;
    for (std::size_t j = 0; j < n; ++j) {
      if (pixel[j] == kNoPoint) continue;
      __builtin_prefetch(keys + pixel[j]);
      if (view.splat) {
        // The disk's rows: its own and, for the small disks of dense clouds, the one on the side
        // of the pixel's centre it lies on.
        const std::size_t w = static_cast<std::size_t>(view.w);
        __builtin_prefetch(front + pixel[j]);
        const bool upper = v[j] - std::floor(v[j]) < 0.5f;
        if (upper && pixel[j] >= w) __builtin_prefetch(front + pixel[j] - w);
        if (!upper && pixel[j] + w < view.front.size()) __builtin_prefetch(front + pixel[j] + w);
      }
    }
    for (std::size_t j = 0; j < n; ++j) {
      if (pixel[j] == kNoPoint) continue;
      ++candidates;
      if (depth) {
        const std::uint64_t key = make_depth_key(z[j], static_cast<std::uint32_t>(chunk.first + b0 + j));
        std::uint64_t& slot = keys[pixel[j]];
        slot = key < slot ? key : slot;
      }
      if (view.splat && disks.splats[j] != 0)
        splat_disk_rows(front, static_cast<std::size_t>(view.w), block_disk(disks, j, u[j], v[j]), z[j],
                        slopes ? SplatSlope{gu[j], gv[j]} : SplatSlope{}, disks.y0[j], disks.y1[j]);
    }
  }
  view.outside += outside;
  view.back_points += back;
  view.candidates += candidates;
}

// After pass 1: the slices' buffers into the view's own, pixels [p0, p1).
void merge_slices(ViewState& view, std::size_t p0, std::size_t p1) {
  for (const auto& k : view.slice_keys)
    for (std::size_t p = p0; p < p1; ++p) view.keys[p] = std::min(view.keys[p], k[p]);
  for (const auto& f : view.slice_front)
    for (std::size_t p = p0; p < p1; ++p) view.front[p] = std::min(view.front[p], f[p]);
}

// The pixel pass, rows [y0, y1): stage 3 for each pixel's winner (for_each_winner_in_window,
// mask_rules.h).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("avx2", "default")))
#endif
void hide_pixels(ViewState& view, const VisibilitySettings& s, int y0, int y1) {
  if (!s.stages.window) return;
  const std::uint64_t* keys = view.keys.data();
  // Surface mode: a pixel beside a silhouette keeps its winner as its front (mask_rules.h).
  for_each_winner_in_window(keys, view.w, view.h, 0, view.w - 1, y0, y1 - 1, true, s.window,
                            [&](int x, int y, std::size_t p, std::uint64_t key, bool hidden) {
                              view.hidden[p] = !hidden ? kWindowShown
                                               : s.mode == VisibilityMode::surface &&
                                                         window_beside_a_silhouette(keys, view.w, view.h, x, y,
                                                                                    depth_of_key(key), s.window)
                                                   ? kWindowBesideSilhouette
                                                   : kWindowGap;
                            });
}

// Surface mode, after hide_pixels on every row: the front surface of each pixel.
void front_pixels(ViewState& view, const VisibilitySettings& s, int y0, int y1) {
  for (int y = y0; y < y1; ++y)
    for (int x = 0; x < view.w; ++x) {
      const std::size_t p = static_cast<std::size_t>(y) * static_cast<std::size_t>(view.w) + static_cast<std::size_t>(x);
      const std::uint64_t key = view.keys[p];
      if (key == kEmptyDepthKey) continue;
      const float depth = view.hidden[p] == kWindowGap ? inserted_front_depth(view.camera, view.keys.data(), view.hidden.data(), view.w,
                                                                view.h, x, y, s.window.radius)
                                         : depth_of_key(key);
      view.front[p] = std::min(view.front[p], depth);
    }
}

// Pass 2 over points [b, e) of a chunk: each one's decision, 0 or 1, into view.decisions; in
// blocks as pass 1, prefetching what it reads.
void decide_range(ViewState& view, const VisibilitySettings& s, const PointChunk& chunk, std::size_t b, std::size_t e) {
  std::uint64_t depth_hidden = 0, window_hidden = 0, added = 0, removed = 0, visible = 0;
  const bool surface = s.mode == VisibilityMode::surface, depth = s.stages.depth, window = s.stages.window;
  const bool normals = !chunk.normals.empty();
  std::uint32_t pixel[kBlock];
  float z[kBlock], u[kBlock], v[kBlock];
  const Vec3f* chunk_normals = normals ? chunk.normals.data() : nullptr;
  auto decide = [&](std::size_t i, std::uint32_t p, float depth_here) -> std::uint8_t {
    if (p == kNoPoint) return 0;
    if (!depth) {
      ++visible;
      return 1;
    }
    const auto index = static_cast<std::uint32_t>(chunk.first + i);
    const bool winner = view.keys[p] == make_depth_key(depth_here, index);
    depth_hidden += !winner;
    const bool pixel_hidden = window && view.hidden[p];
    // Shown by stages 2 and 3: what pixel mode returns, and what surface mode adds to or removes.
    const bool shown = winner && !pixel_hidden;
    window_hidden += winner && pixel_hidden;
    if (!surface) {
      visible += shown;
      return shown;
    }
    // Every candidate, the winners stage 3 hid too (compute_visibility).
    const float winner_depth = pixel_hidden && view.hidden[p] == kWindowGap ? std::numeric_limits<float>::quiet_NaN()
                                                                            : depth_of_key(view.keys[p]);
    const bool seen = on_visible_surface(view.tolerance, depth_here, view.front.data(), view.w, view.h, p,
                                         [winner_depth] { return PixelWinner{winner_depth}; }, i, chunk.positions[i],
                                         normals ? &chunk.normals[i] : nullptr);
    visible += seen;
    added += seen && !shown;
    removed += !seen && shown;
    return seen;
  };
  std::uint8_t* decisions = view.decisions.data();
  for (std::size_t b0 = b; b0 < e; b0 += kBlock) {
    const std::size_t n = std::min(kBlock, e - b0);
    project_block(view.projection, chunk.positions.data() + b0, chunk_normals ? chunk_normals + b0 : nullptr, n, pixel, z, u, v);
    for (std::size_t j = 0; j < n; ++j) {
      if (pixel[j] == kNoPoint) continue;
      __builtin_prefetch(view.keys.data() + pixel[j]);
      if (window) __builtin_prefetch(view.hidden.data() + pixel[j]);
      if (surface) __builtin_prefetch(view.front.data() + pixel[j]);
    }
    for (std::size_t j = 0; j < n; ++j) decisions[b0 + j] = decide(b0 + j, pixel[j], z[j]);
  }
  view.depth_hidden += depth_hidden;
  view.window_hidden += window_hidden;
  view.added += added;
  view.removed += removed;
  view.visible += visible;
}

// The decisions of points [b, e) of the chunk (b a multiple of 8) as mask bytes.
void pack_bits(ViewState& view, std::size_t b, std::size_t e) {
  const std::uint8_t* d = view.decisions.data();
  for (std::size_t i = b; i < e; i += 8) {
    unsigned byte = 0;
    const std::size_t stop = std::min(e, i + 8);
    for (std::size_t k = i; k < stop; ++k) byte |= static_cast<unsigned>(d[k]) << (k - i);
    view.bits[i / 8] = static_cast<std::uint8_t>(byte);
  }
}

struct Run {
  const std::string& path;
  std::span<const Camera> cameras;
  const VisibilitySettings& settings;
  const MaskSink& on_bits;
  std::size_t chunk_points;
  const StreamPart& part;
  PointReadOptions read;
  StreamStats& stats;
  int threads;
  CoordinateBounds bounds;  // of the points the last pass 1 read
  const StepProgress& progress;
  std::string step;          // the pass each_chunk reports as
  std::uint64_t total = 0;   // this process's points, 0 when unknown
};

// One pass over this process's points; `body(chunk)` for each chunk, in order. Returns the reader's coordinate bounds. Throws bad_argument past
// kNoPoint points (the keys' index is 32-bit).
template <class Body>
CoordinateBounds each_chunk(Run& run, const Body& body) {
  PointChunkReader reader(run.path, run.read);
  reader.select(run.part.first, run.part.end);
  ChunkPipeline chunks(reader, run.chunk_points);
  std::uint64_t done = 0;
  if (run.progress) run.progress(run.step, 0, run.total);
  while (const PointChunk* chunk = chunks.next()) {
    if (chunk->first + chunk->size() >= kNoPoint)
      throw_bad_argument(run.path + ": more than 2^32 - 2 points; the depth keys hold a 32-bit point index");
    body(*chunk);
    done += chunk->size();
    if (run.progress) run.progress(run.step, done, run.total);
  }
  ++run.stats.file_passes;
  return reader.coordinate_bounds();
}

// Tasks of (view, slice of the chunk's points): one per view when there are enough views to keep
// every thread busy, else as many slices of each view as there are threads per view.
std::size_t slices_per_view(const Run& run, std::size_t views) {
  return std::max<std::size_t>(1, static_cast<std::size_t>(run.threads) / views);
}

void pass1(Run& run, std::vector<std::unique_ptr<ViewState>>& views, std::uint64_t& points_read) {
  const std::size_t count = views.size();
  const std::size_t slices = slices_per_view(run, count);
  if (slices > 1)
    for (auto& v : views)
      if (v->slice_keys.size() != slices - 1) v->add_slices(slices);
  run.bounds = each_chunk(run, [&](const PointChunk& chunk) {
    const std::size_t m = chunk.size();
    points_read += m;
    parallel_ranges(count * slices, run.threads, 1, [&](std::size_t b, std::size_t e) {
      for (std::size_t t = b; t < e; ++t) {
        ViewState& v = *views[t / slices];
        const std::size_t slice = t % slices;
        project_range(v, run.settings, chunk, m * slice / slices, m * (slice + 1) / slices, v.keys_of(slice), v.front_of(slice));
      }
    });
  });
  if (slices == 1) return;
  constexpr std::size_t kPixels = std::size_t{1} << 16;
  for (auto& v : views)
    parallel_ranges(v->keys.size(), run.threads, kPixels, [&](std::size_t b, std::size_t e) { merge_slices(*v, b, e); });
}

void pass2(Run& run, std::vector<std::unique_ptr<ViewState>>& views, std::size_t first_view) {
  const std::size_t count = views.size();
  const std::size_t slices = slices_per_view(run, count);
  each_chunk(run, [&](const PointChunk& chunk) {
    const std::size_t m = chunk.size();
    for (auto& v : views) {
      v->decisions.resize(m);
      v->bits.assign((m + 7) / 8, 0);
    }
    parallel_ranges(count * slices, run.threads, 1, [&](std::size_t b, std::size_t e) {
      for (std::size_t t = b; t < e; ++t) {
        const std::size_t k = t / slices, slice = t % slices;
        decide_range(*views[k], run.settings, chunk, m * slice / slices, m * (slice + 1) / slices);
      }
    });
    parallel_ranges(count * slices, run.threads, 1, [&](std::size_t b, std::size_t e) {
      for (std::size_t t = b; t < e; ++t) {
        const std::size_t k = t / slices, slice = t % slices;
        // Slice ends on multiples of 8, so that each slice owns its mask bytes.
        const std::size_t lo = std::min(m, (m * slice / slices + 7) / 8 * 8);
        const std::size_t hi = slice + 1 == slices ? m : std::min(m, (m * (slice + 1) / slices + 7) / 8 * 8);
        if (lo < hi) pack_bits(*views[k], lo, hi);
      }
    });
    for (std::size_t k = 0; k < count; ++k)
      run.on_bits(MaskBits{first_view + k, chunk.first, m, std::span<const std::uint8_t>(views[k]->bits)});
  });
}

void pixel_pass(Run& run, std::vector<std::unique_ptr<ViewState>>& views) {
  constexpr std::size_t kRows = 16;
  // Tasks of kRows rows of one view; stage 3 everywhere first, since the front surface of a hidden
  // pixel depends on its neighbours' flags.
  std::vector<std::pair<std::size_t, int>> tasks;
  for (std::size_t k = 0; k < views.size(); ++k)
    for (int y = 0; y < views[k]->h; y += static_cast<int>(kRows)) tasks.emplace_back(k, y);
  auto each = [&](auto&& f) {
    parallel_ranges(tasks.size(), run.threads, 1, [&](std::size_t b, std::size_t e) {
      for (std::size_t t = b; t < e; ++t) {
        ViewState& v = *views[tasks[t].first];
        f(v, tasks[t].second, std::min(v.h, tasks[t].second + static_cast<int>(kRows)));
      }
    });
  };
  each([&](ViewState& v, int y0, int y1) { hide_pixels(v, run.settings, y0, y1); });
  if (run.settings.mode == VisibilityMode::surface)
    each([&](ViewState& v, int y0, int y1) { front_pixels(v, run.settings, y0, y1); });
}

}  // namespace

std::uint64_t stream_bytes_per_view(const Camera& camera, const VisibilitySettings& settings) {
  const auto pixels = static_cast<std::uint64_t>(camera.width) * static_cast<std::uint64_t>(camera.height);
  return pixels * (settings.mode == VisibilityMode::surface ? 13 : 9);
}

StreamStats stream_visible_masks(const std::string& path, std::span<const Camera> cameras,
                                 const VisibilitySettings& settings, const MaskSink& on_bits,
                                 const StreamSettings& stream, const StreamPart& part) {
  const auto t_start = Clock::now();
  for (const Camera& camera : cameras) check_visibility_inputs(camera, PointsView{}, settings);
  if (settings.stages.window) {
    check_window_settings(settings.window);
    if (settings.mode == VisibilityMode::surface) check_fill_settings(settings.fill);
  }
  if (part.first % 8 != 0)
    throw_bad_argument("a streamed part must start at a multiple of 8 points; got " + std::to_string(part.first));
  if (!on_bits) throw_bad_argument("stream_visible_masks: no mask sink");
  const std::size_t chunk_points = std::max<std::size_t>(8, (stream.chunk_points + 7) / 8 * 8);

  StreamStats st;
  PointReadOptions read;
  st.file = PointChunkReader(path, read).info();
  const PointFileInfo& info = st.file;
  if (info.record_size == 0 && (part.first != 0 || part.end != std::numeric_limits<std::uint64_t>::max()))
    throw_bad_argument(path + ": a " + std::string(point_file_format_name(info.format)) +
                       " file cannot be split between processes (its records have no fixed size); convert it to "
                       "binary PLY");
  if (info.count_known && info.point_count >= kNoPoint)
    throw_bad_argument(path + ": " + std::to_string(info.point_count) +
                       " points; a streamed run takes at most 2^32 - 2 (the depth keys hold a 32-bit point index)");
  st.points = info.count_known ? info.point_count : 0;
  st.views.resize(cameras.size());
  if (cameras.empty()) return st;
  // This process's points, for the progress lines; 0 while unknown (text).
  const std::uint64_t part_points =
      info.count_known ? std::min<std::uint64_t>(part.end, info.point_count) - std::min<std::uint64_t>(part.first, info.point_count) : 0;

  const int threads = resolved_threads(settings.threads);
  const bool surface = settings.mode == VisibilityMode::surface;
  bool origin_checked = false;
  // The first whole pass tells whether the reader's guess of the origin (LAS: from the header's
  // bounds; text: the first point's; PLY: none) is the whole-file reader's; when not, that pass is
  // repeated with it (point_stream.h).
  auto origin_holds = [&](const CoordinateBounds& local) {
    if (origin_checked) return true;
    const CoordinateBounds all = reduce_bounds(local, part);
    if (all.empty()) return true;  // no point read (yet): nothing to tell, and nothing placed wrong
    origin_checked = true;
    const Vec3d actual = origin_for_bounds(info, all);
    const Vec3d used = read.origin.value_or(info.origin);
    if (actual.x == used.x && actual.y == used.y && actual.z == used.z) return true;
    read.origin = actual;
    st.origin_repeated = true;
    return false;
  };

  double spacing = settings.point_spacing;
  if (surface && !(spacing > 0)) {
    const auto t = Clock::now();
    if (stream.progress) stream.progress("spacing", 0, part_points);
    for (;;) {
      CoordinateBounds bounds;
      spacing = stream_point_spacing_pass(path, 2048, 1, part, read, &bounds, &st.file_passes);
      if (origin_holds(bounds)) break;
    }
    st.spacing_estimated = true;
    st.ms_spacing = ms_since(t);
    if (stream.progress) stream.progress("spacing", part_points, part_points);
  }
  st.point_spacing = surface ? spacing : 0;
  if (!info.has_normals && settings.stages.back_points)
    st.warnings.push_back("the cloud has no normals: back-point removal (stage 1) skipped");

  // Batches: as many views as the view memory holds, at least one.
  std::vector<std::pair<std::size_t, std::size_t>> batches;
  for (std::size_t k = 0; k < cameras.size();) {
    std::size_t end = k + 1;
    std::uint64_t bytes = stream_bytes_per_view(cameras[k], settings);
    while (end < cameras.size() && stream.view_memory > 0 &&
           bytes + stream_bytes_per_view(cameras[end], settings) <= stream.view_memory)
      bytes += stream_bytes_per_view(cameras[end++], settings);
    if (stream.view_memory == 0) end = cameras.size();
    batches.emplace_back(k, end);
    k = end;
  }
  st.batches = batches.size();
  for (const auto& [b, e] : batches) st.views_per_batch = std::max(st.views_per_batch, e - b);

  // The cameras are in world coordinates (as everywhere in the library); the passes work relative
  // to the origin the points are read with, so the cameras are moved into that frame, again when a
  // pass finds that the origin must change.
  std::vector<Camera> local_cameras(cameras.begin(), cameras.end());
  const auto place_cameras = [&] {
    PointsView frame;
    frame.origin = read.origin.value_or(info.origin);
    for (std::size_t k = 0; k < cameras.size(); ++k) local_cameras[k] = in_local_frame(cameras[k], frame).camera;
  };
  place_cameras();
  Run run{path, local_cameras, settings, on_bits, chunk_points, part, read, st, threads, {}, stream.progress, {}, part_points};
  const auto step_name = [&](const char* pass, std::size_t first_view, std::size_t end_view) {
    if (batches.size() == 1) return std::string(pass);
    const std::string views = end_view - first_view == 1
                                  ? "view " + std::to_string(end_view)
                                  : "views " + std::to_string(first_view + 1) + "-" + std::to_string(end_view);
    return std::string(pass) + " (" + views + " of " + std::to_string(cameras.size()) + ")";
  };
  std::uint64_t points_read = 0;
  for (const auto& batch : batches) {
    // Plain variables, not a structured binding: clang 14 cannot capture those in a lambda.
    const std::size_t first_view = batch.first, end_view = batch.second;
    std::vector<std::unique_ptr<ViewState>> views;
    const auto make_views = [&] {
      views.clear();
      for (std::size_t k = first_view; k < end_view; ++k)
        views.push_back(std::make_unique<ViewState>(local_cameras[k], settings, info.has_normals, spacing));
    };
    make_views();

    auto t = Clock::now();
    run.step = step_name("depth pass", first_view, end_view);
    for (;;) {
      points_read = 0;
      run.read = read;
      agree(part, [&] { pass1(run, views, points_read); });
      if (origin_holds(run.bounds)) break;
      place_cameras();
      make_views();
    }
    st.ms_pass1 += ms_since(t);

    t = Clock::now();
    for (auto& v : views) {
      if (part.min_u64) {
        part.min_u64(v->keys);
        st.bytes_reduced += v->keys.size() * sizeof(std::uint64_t);
      }
      if (part.min_u32 && v->splat) {
        // Positive floats and +inf order as their bit patterns: a min over the bits is the min.
        part.min_u32(std::span<std::uint32_t>(reinterpret_cast<std::uint32_t*>(v->front.data()), v->front.size()));
        st.bytes_reduced += v->front.size() * sizeof(float);
      }
    }
    st.ms_reduce += ms_since(t);

    t = Clock::now();
    pixel_pass(run, views);
    st.ms_pixels += ms_since(t);

    t = Clock::now();
    run.step = step_name("mask pass", first_view, end_view);
    // The first pass has counted a file whose header did not say.
    if (run.total == 0) run.total = points_read;
    agree(part, [&] { pass2(run, views, first_view); });
    st.ms_pass2 += ms_since(t);

    std::vector<std::uint64_t> counts(kSummedViewCounts * views.size());
    for (std::size_t k = 0; k < views.size(); ++k) put_summed_counts(views[k]->stats(), &counts[kSummedViewCounts * k]);
    if (part.sum_u64) part.sum_u64(counts);
    for (std::size_t k = 0; k < views.size(); ++k) take_summed_counts(&counts[kSummedViewCounts * k], st.views[first_view + k]);
  }
  if (!info.count_known) st.points = points_read;
  for (VisibilityStats& vs : st.views) vs.points_in = info.count_known ? info.point_count : points_read;
  st.file.origin = read.origin.value_or(info.origin);
  st.ms_total = ms_since(t_start);
  return st;
}

}  // namespace pointvis
