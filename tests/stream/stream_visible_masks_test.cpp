// Streamed visibility (include/pointvis/stream.h) against the in-memory fast path: the masks of
// stream_visible_masks must equal compute_visible_mask's on the same cloud in file order with the
// same settings and point spacing, bit for bit and count for count, whatever the chunk size, the
// thread count, the views per batch, the file format, and however the points are split between
// processes (here threads meeting at a barrier, as MPI ranks would).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <tuple>

#include "pointvis/error.h"
#include "pointvis/eval.h"
#include "pointvis/io.h"
#include "pointvis/scan_io.h"
#include "pointvis/stream.h"
#include "pointvis/visibility.h"
#include "stream_test_support.h"
#include "test_support.h"

namespace pointvis {
namespace {

using test::TempDir;

// Per view, one byte per point (0/1), from the sink's bits; checks the sink's order contract.
struct CollectedMasks {
  std::vector<std::vector<std::uint8_t>> masks;
  MaskSink sink(std::size_t views, std::uint64_t points, std::uint64_t first = 0) {
    masks.assign(views, std::vector<std::uint8_t>(points, 9));
    next.assign(views, first);
    return [this](const MaskBits& m) {
      EXPECT_EQ(m.first % 8, 0u);
      EXPECT_EQ(m.first, next[m.view]) << "slices out of order";
      next[m.view] = m.first + m.count;
      EXPECT_EQ(m.bytes.size(), (m.count + 7) / 8);
      for (std::uint64_t k = 0; k < m.count; ++k) masks[m.view][m.first + k] = (m.bytes[k / 8] >> (k % 8)) & 1;
      if (m.count % 8 != 0) {
        EXPECT_EQ(m.bytes.back() >> (m.count % 8), 0) << "bits past the count must be 0";
      }
    };
  }
  std::vector<std::uint64_t> next;
};

Camera look_at(Vec3d eye, Vec3d target, int size, double fov = 40) {
  return test::look_at(eye, target, size, size, fov);
}

// Views of every kind: around the cloud, a close-up, an orthographic one, a distorted one, one
// looking away (everything culled) and one from inside the box.
std::vector<Camera> cameras_around(const PointCloud& cloud, int size) {
  const Bounds b = bounding_box(cloud.positions);
  const Vec3d c = (to_double(b.min) + to_double(b.max)) * 0.5;
  const double r = length(to_double(b.max) - to_double(b.min));
  std::vector<Camera> cams;
  for (Vec3d dir : {Vec3d{0, 0, 1}, Vec3d{1, 0.3, 0.2}, Vec3d{-0.4, 1, -0.7}})
    cams.push_back(frame_bounds(b.min, b.max, size, size, 40, dir));
  cams.push_back(look_at(c + Vec3d{0.05, 0.1, 0.6} * r, c, size, 30));  // close-up
  LookAt ortho;
  ortho.eye = c + Vec3d{0, 0, 2} * r;
  ortho.target = c;
  ortho.width = ortho.height = size;
  ortho.ortho_height = 0.8 * r;
  cams.push_back(make_look_at_camera(ortho));
  Camera distorted = frame_bounds(b.min, b.max, size, size + 16, 50, {0.3, -1, 0.5});
  distorted.distortion = {-0.12, 0.03, 0.0, 0.001, -0.002};
  cams.push_back(distorted);
  cams.push_back(look_at(c + Vec3d{3 * r, 0, 0}, c + Vec3d{6 * r, 0, 0}, size));  // looks away
  cams.push_back(look_at(c, c + Vec3d{1, 0.2, 0}, size, 90));                      // inside
  // Cameras are in world coordinates: a cloud read with an origin (georeferenced) has them there.
  // in_local_frame with the opposite origin moves a camera from the cloud's frame into the world.
  PointsView to_world;
  to_world.origin = Vec3d{0, 0, 0} - cloud.origin;
  for (Camera& cam : cams) cam = in_local_frame(cam, to_world).camera;
  return cams;
}

void expect_same_stats(const VisibilityStats& a, const VisibilityStats& b) {
  EXPECT_EQ(a.points_in, b.points_in);
  EXPECT_EQ(a.outside_view, b.outside_view);
  EXPECT_EQ(a.back_points, b.back_points);
  EXPECT_EQ(a.depth_hidden, b.depth_hidden);
  EXPECT_EQ(a.window_hidden, b.window_hidden);
  EXPECT_EQ(a.surface_added, b.surface_added);
  EXPECT_EQ(a.surface_removed, b.surface_removed);
  EXPECT_EQ(a.visible, b.visible);
}

struct Reference {
  std::vector<std::vector<std::uint8_t>> masks;
  std::vector<VisibilityStats> stats;
};
Reference in_memory(const PointCloud& cloud, std::span<const Camera> cams, const VisibilitySettings& s) {
  Reference r;
  VisibilityScratch scratch;
  for (const Camera& c : cams) {
    std::vector<std::uint8_t> mask(cloud.size());
    r.stats.push_back(compute_visible_mask(c, view(cloud), s, mask, scratch));
    r.masks.push_back(std::move(mask));
  }
  return r;
}

std::size_t differences(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
  std::size_t d = a.size() == b.size() ? 0 : std::max(a.size(), b.size());
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) d += a[i] != b[i];
  return d;
}

// Streams `path` in several configurations and compares every view with the reference.
void expect_stream_equals(const std::string& path, const PointCloud& cloud, std::span<const Camera> cams,
                          const VisibilitySettings& s, const std::string& what) {
  SCOPED_TRACE(what);
  const Reference ref = in_memory(cloud, cams, s);
  struct Config {
    int threads;
    std::size_t chunk;
    std::uint64_t view_memory;
  };
  const std::uint64_t one_view = stream_bytes_per_view(cams[0], s);
  for (const Config& config : {Config{1, 1 << 20, 0}, Config{2, 4096, 0}, Config{2, 1000, one_view}, Config{2, 9999, 3 * one_view}}) {
    SCOPED_TRACE("threads " + std::to_string(config.threads) + ", chunk " + std::to_string(config.chunk) +
                 ", view memory " + std::to_string(config.view_memory));
    VisibilitySettings settings = s;
    settings.threads = config.threads;
    StreamSettings stream;
    stream.chunk_points = config.chunk;
    stream.view_memory = config.view_memory;
    CollectedMasks got;
    const StreamStats st = stream_visible_masks(path, cams, settings, got.sink(cams.size(), cloud.size()), stream);
    EXPECT_EQ(st.points, cloud.size());
    for (std::size_t k = 0; k < cams.size(); ++k) {
      SCOPED_TRACE("view " + std::to_string(k));
      EXPECT_EQ(differences(got.masks[k], ref.masks[k]), 0u);
      expect_same_stats(st.views[k], ref.stats[k]);
    }
  }
}

// The dragon with a few hundred exact duplicates (ties in depth go to the lower index).
PointCloud dragon_with_duplicates() {
  PointCloud cloud = read_point_cloud(test::data_path("dragon_res2.ply"));
  for (std::size_t i = 0; i < 400; ++i) {
    cloud.positions.push_back(cloud.positions[i * 211]);
    cloud.normals.push_back(cloud.normals[i * 211]);
  }
  cloud.colors.clear();
  cloud.extra.clear();
  return cloud;
}

void run_every_setting(const std::string& path, const PointCloud& cloud, std::span<const Camera> cams, const std::string& what) {
  VisibilitySettings s;
  s.point_spacing = estimate_point_spacing(cloud.positions);
  s.mode = VisibilityMode::pixel;
  expect_stream_equals(path, cloud, cams, s, what + ", pixel");
  s.mode = VisibilityMode::surface;
  expect_stream_equals(path, cloud, cams, s, what + ", surface");
  VisibilitySettings v = s;
  v.mode = VisibilityMode::pixel;
  v.window.empty_pixels_as_zero = true;
  expect_stream_equals(path, cloud, std::span(cams).first(2), v, what + ", pixel, 3x3 zero-initialised");
  v = s;
  v.window.radius = 2;
  v.window.k = 8;
  v.window.empty_pixels_as_zero = true;
  v.surface_tolerance = 0.002;
  expect_stream_equals(path, cloud, std::span(cams).first(2), v, what + ", surface, 5x5 zero-initialised, fixed tolerance");
  v = s;
  v.mode = VisibilityMode::pixel;
  v.stages.window = false;
  expect_stream_equals(path, cloud, std::span(cams).first(2), v, what + ", pixel, cull + depth");
  v.stages.depth = false;
  v.stages.back_points = false;
  expect_stream_equals(path, cloud, std::span(cams).first(2), v, what + ", pixel, cull only");
}

TEST(StreamVisibleMasks, EqualsTheInMemoryMasksWithNormals) {
  TempDir dir;
  const PointCloud cloud = dragon_with_duplicates();
  const std::string path = dir.file("dragon.ply");
  write_ply(path, cloud);
  run_every_setting(path, cloud, cameras_around(cloud, 192), "dragon with normals");
}

TEST(StreamVisibleMasks, EqualsTheInMemoryMasksWithoutNormals) {
  TempDir dir;
  PointCloud cloud = dragon_with_duplicates();
  cloud.normals.clear();
  const std::string path = dir.file("dragon.ply");
  write_ply(path, cloud);
  run_every_setting(path, cloud, cameras_around(cloud, 160), "dragon without normals");
}

TEST(StreamVisibleMasks, EveryFileFormatGivesTheMasksOfItsCloud) {
  TempDir dir;
  PointCloud cloud = test::random_sphere({0.5f, 1.0f, -2.0f}, 1.5f, 6000, 5);
  const std::vector<Camera> cams = cameras_around(cloud, 96);
  PlyWriteOptions ascii;
  ascii.format = PlyFormat::ascii;
  write_ply(dir.file("a.ply"), cloud, ascii);
  write_xyz(dir.file("a.xyz"), cloud);
  PointCloud no_normals = cloud;
  no_normals.normals.clear();
  write_point_cloud(dir.file("a.las"), no_normals);
  for (const std::string name : {"a.ply", "a.xyz", "a.las"}) {
    const PointCloud as_read = read_point_cloud(dir.file(name));
    VisibilitySettings s;
    s.point_spacing = estimate_point_spacing(as_read.positions);
    for (VisibilityMode mode : {VisibilityMode::pixel, VisibilityMode::surface}) {
      s.mode = mode;
      expect_stream_equals(dir.file(name), as_read, cams, s, name + (mode == VisibilityMode::pixel ? ", pixel" : ", surface"));
    }
  }
}

TEST(StreamVisibleMasks, LasWithMisleadingHeaderBoundsRepeatsAPassAndStillAgrees) {
  TempDir dir;
  test::LasPoints las;
  las.offset = {500000.0, 4000000.0, 50.0};
  las.scale = {0.001, 0.001, 0.001};
  const PointCloud sphere = test::random_sphere({0, 0, 0}, 20.0f, 5000, 9);
  for (const Vec3f& p : sphere.positions)
    las.xyz.push_back({static_cast<std::int32_t>(std::lround(p.x * 1000)), static_cast<std::int32_t>(std::lround(p.y * 1000)),
                       static_cast<std::int32_t>(std::lround(p.z * 1000))});
  las.true_bounds = false;
  const std::string path = dir.file("misleading.las");
  test::write_test_las(path, las);
  const LasData data = read_las(path);
  ASSERT_NE(data.points.origin, (Vec3d{0, 0, 0}));
  const std::vector<Camera> cams = cameras_around(data.points, 128);
  for (double spacing : {estimate_point_spacing(data.points.positions), 0.0}) {
    VisibilitySettings s;
    s.mode = VisibilityMode::surface;
    s.point_spacing = spacing;
    VisibilitySettings ref_settings = s;
    ref_settings.point_spacing = estimate_point_spacing(data.points.positions);
    const Reference ref = in_memory(data.points, cams, ref_settings);
    CollectedMasks got;
    const StreamStats st = stream_visible_masks(path, cams, s, got.sink(cams.size(), data.points.size()));
    EXPECT_TRUE(st.origin_repeated);
    EXPECT_EQ(st.file.origin, data.points.origin);
    for (std::size_t k = 0; k < cams.size(); ++k) EXPECT_EQ(differences(got.masks[k], ref.masks[k]), 0u) << "view " << k;
  }
}

TEST(StreamVisibleMasks, GeoreferencedPlyAndTextFindTheirOriginAndAgree) {
  // UTM-like coordinates in double PLY properties and in text: the whole-file readers keep them
  // relative to an origin from every point; the streamed run finds it after a pass and repeats it.
  TempDir dir;
  PointCloud cloud = test::random_sphere({0, 0, 0}, 20.0f, 4000, 5);
  cloud.origin = {500000.0, 4000000.0, 0.0};
  write_ply(dir.file("utm.ply"), cloud);
  write_xyz(dir.file("utm.xyz"), cloud);
  for (const std::string& path : {dir.file("utm.ply"), dir.file("utm.xyz")}) {
    SCOPED_TRACE(path);
    const PointCloud whole = read_point_cloud(path);
    ASSERT_NE(whole.origin, (Vec3d{0, 0, 0}));
    const std::vector<Camera> cams = cameras_around(whole, 96);
    VisibilitySettings s = test::pixel_mode();
    s.point_spacing = estimate_point_spacing(whole.positions);
    const Reference ref = in_memory(whole, cams, s);
    CollectedMasks got;
    const StreamStats st = stream_visible_masks(path, cams, s, got.sink(cams.size(), whole.size()));
    EXPECT_TRUE(st.origin_repeated);
    EXPECT_EQ(st.file.origin, whole.origin);
    for (std::size_t k = 0; k < cams.size(); ++k) EXPECT_EQ(differences(got.masks[k], ref.masks[k]), 0u) << "view " << k;
  }
}

TEST(StreamVisibleMasks, LasOfOnePointKeepsReadLasOrigin) {
  // One point far from the origin: no spacing can be estimated (fewer than 2 points), so the first
  // whole pass that tells the origin is pass 1, not the spacing pass.
  TempDir dir;
  test::LasPoints las;
  las.offset = {500000.0, 4000000.0, 0.0};
  las.xyz = {{12345, -6789, 1000}};
  las.true_bounds = false;
  test::write_test_las(dir.file("one.las"), las);
  const LasData data = read_las(dir.file("one.las"));
  const Vec3f p = data.points.positions[0];
  const Vec3d world = to_double(p) + data.points.origin;  // cameras are in world coordinates
  const std::vector<Camera> cams{look_at(world + Vec3d{0, 0, 5}, world, 64)};
  VisibilitySettings s;
  s.mode = VisibilityMode::surface;
  CollectedMasks got;
  const StreamStats st = stream_visible_masks(dir.file("one.las"), cams, s, got.sink(1, 1));
  EXPECT_EQ(st.file.origin, data.points.origin);
  EXPECT_EQ(got.masks[0], std::vector<std::uint8_t>{1});
}

TEST(StreamPointSpacing, EqualsTheInMemoryEstimateAndIsDeterministic) {
  TempDir dir;
  const PointCloud dragon = dragon_with_duplicates();
  write_ply(dir.file("dragon.ply"), dragon);
  const double in_memory = estimate_point_spacing(dragon.positions);
  const double streamed = stream_point_spacing(dir.file("dragon.ply"));
  EXPECT_EQ(streamed, in_memory);
  EXPECT_EQ(stream_point_spacing(dir.file("dragon.ply")), streamed);
  for (std::uint64_t seed : {2u, 77u}) EXPECT_EQ(stream_point_spacing(dir.file("dragon.ply"), 500, seed),
                                                 estimate_point_spacing(dragon.positions, 500, seed));
  // Fewer points than samples: every point is a sample.
  const PointCloud small = test::random_sphere({0, 0, 0}, 1, 700, 4);
  write_xyz(dir.file("small.xyz"), small);
  EXPECT_EQ(stream_point_spacing(dir.file("small.xyz")), estimate_point_spacing(read_point_cloud(dir.file("small.xyz")).positions));
  // Degenerate clouds.
  test::write_text(dir.file("one.xyz"), "1 2 3\n");
  EXPECT_EQ(stream_point_spacing(dir.file("one.xyz")), 0.0);
  test::write_text(dir.file("same.xyz"), "1 2 3\n1 2 3\n1 2 3\n");
  EXPECT_EQ(stream_point_spacing(dir.file("same.xyz")), estimate_point_spacing(read_point_cloud(dir.file("same.xyz")).positions));
}

TEST(StreamVisibleMasks, EstimatesTheSpacingItselfInSurfaceMode) {
  TempDir dir;
  const PointCloud dragon = dragon_with_duplicates();
  write_ply(dir.file("dragon.ply"), dragon);
  const std::vector<Camera> cams = cameras_around(dragon, 128);
  VisibilitySettings s;
  s.mode = VisibilityMode::surface;
  CollectedMasks got;
  const StreamStats st = stream_visible_masks(dir.file("dragon.ply"), cams, s, got.sink(cams.size(), dragon.size()));
  EXPECT_TRUE(st.spacing_estimated);
  EXPECT_EQ(st.point_spacing, estimate_point_spacing(dragon.positions));
  EXPECT_EQ(st.file_passes, 3u);  // spacing, pass 1, pass 2
  s.point_spacing = st.point_spacing;
  const Reference ref = in_memory(dragon, cams, s);
  for (std::size_t k = 0; k < cams.size(); ++k) EXPECT_EQ(differences(got.masks[k], ref.masks[k]), 0u) << "view " << k;
}

TEST(StreamVisibleMasks, ProgressFollowsEachPassOfEachBatchToThePointCount) {
  TempDir dir;
  const PointCloud dragon = dragon_with_duplicates();
  write_ply(dir.file("dragon.ply"), dragon);
  std::vector<Camera> cams = cameras_around(dragon, 64);
  cams.resize(3);  // three views of one size
  VisibilitySettings s;
  s.mode = VisibilityMode::surface;
  StreamSettings stream;
  stream.chunk_points = dragon.size() / 5;  // several chunks a pass
  stream.view_memory = stream_bytes_per_view(cams[0], s) * 2;  // batches of 2 views: 1-2, 3
  std::vector<std::tuple<std::string, std::size_t, std::size_t>> calls;
  stream.progress = [&](std::string_view step, std::size_t done, std::size_t total) {
    calls.emplace_back(std::string(step), done, total);
  };
  CollectedMasks got;
  const StreamStats st = stream_visible_masks(dir.file("dragon.ply"), cams, s, got.sink(cams.size(), dragon.size()), stream);
  ASSERT_EQ(st.batches, 2u);
  // Each step in order, from 0 to the point count, with the chunks between.
  std::vector<std::string> steps;
  for (std::size_t i = 0; i < calls.size(); ++i) {
    const auto& [step, done, total] = calls[i];
    EXPECT_EQ(total, dragon.size()) << step;
    if (steps.empty() || steps.back() != step) {
      steps.push_back(step);
      EXPECT_EQ(done, 0u) << step << " starts at 0";
    } else {
      EXPECT_GT(done, std::get<1>(calls[i - 1])) << step;
    }
    if (i + 1 == calls.size() || std::get<0>(calls[i + 1]) != step) {
      EXPECT_EQ(done, total) << step << " ends at the count";
    }
  }
  EXPECT_EQ(steps, (std::vector<std::string>{"spacing", "depth pass (views 1-2 of 3)", "mask pass (views 1-2 of 3)",
                                              "depth pass (view 3 of 3)", "mask pass (view 3 of 3)"}));
  EXPECT_GT(calls.size(), 1 + 4 * st.batches) << "the passes report chunk by chunk";
}

TEST(StreamVisibleMasks, SplitBetweenProcessesGivesTheSameMasks) {
  TempDir dir;
  PointCloud cloud = dragon_with_duplicates();
  const std::string path = dir.file("dragon.ply");
  write_ply(path, cloud);
  const std::vector<Camera> cams = cameras_around(cloud, 128);
  for (VisibilityMode mode : {VisibilityMode::pixel, VisibilityMode::surface}) {
    VisibilitySettings s;
    s.mode = mode;
    s.threads = 1;
    CollectedMasks alone;
    const StreamStats single = stream_visible_masks(path, cams, s, alone.sink(cams.size(), cloud.size()));
    for (int ranks : {2, 3, 4}) {
      SCOPED_TRACE(std::to_string(ranks) + " processes");
      test::InProcessGroup group(ranks);
      std::vector<CollectedMasks> got(static_cast<std::size_t>(ranks));
      std::vector<StreamStats> stats(static_cast<std::size_t>(ranks));
      const std::uint64_t n = cloud.size();
      group.run([&](int r) {
        // Parts on multiples of 8 (the MPI driver's split).
        const std::uint64_t first = n * static_cast<std::uint64_t>(r) / ranks / 8 * 8;
        const std::uint64_t end = r + 1 == ranks ? n : n * static_cast<std::uint64_t>(r + 1) / ranks / 8 * 8;
        StreamPart part = group.part(first, end);
        StreamSettings stream;
        stream.chunk_points = 5000;
        stats[static_cast<std::size_t>(r)] =
            stream_visible_masks(path, cams, s, got[static_cast<std::size_t>(r)].sink(cams.size(), n, first), stream, part);
        EXPECT_EQ(got[static_cast<std::size_t>(r)].next[0], end);
      });
      for (std::size_t k = 0; k < cams.size(); ++k) {
        std::vector<std::uint8_t> joined(n, 9);
        for (int r = 0; r < ranks; ++r) {
          const auto& m = got[static_cast<std::size_t>(r)].masks[k];
          const std::uint64_t first = n * static_cast<std::uint64_t>(r) / ranks / 8 * 8;
          const std::uint64_t end = r + 1 == ranks ? n : n * static_cast<std::uint64_t>(r + 1) / ranks / 8 * 8;
          std::copy(m.begin() + static_cast<std::ptrdiff_t>(first), m.begin() + static_cast<std::ptrdiff_t>(end),
                    joined.begin() + static_cast<std::ptrdiff_t>(first));
        }
        EXPECT_EQ(differences(joined, alone.masks[k]), 0u) << "view " << k;
        for (int r = 0; r < ranks; ++r) expect_same_stats(stats[static_cast<std::size_t>(r)].views[k], single.views[k]);
      }
      EXPECT_EQ(stats[0].point_spacing, single.point_spacing);
    }
  }
}

TEST(StreamVisibleMaskFiles, WritesBitsAndTextAtomically) {
  TempDir dir;
  PointCloud cloud = test::random_sphere({0, 0, 0}, 1, 3001, 2);
  write_ply(dir.file("s.ply"), cloud);
  const std::vector<Camera> cams = cameras_around(cloud, 64);
  VisibilitySettings s = test::pixel_mode();
  s.point_spacing = estimate_point_spacing(cloud.positions);
  const Reference ref = in_memory(cloud, cams, s);
  std::vector<std::string> bits, text;
  for (std::size_t k = 0; k < cams.size(); ++k) {
    bits.push_back(dir.file("v" + std::to_string(k) + ".bits"));
    text.push_back(dir.file("v" + std::to_string(k) + ".txt"));
  }
  StreamSettings stream;
  stream.chunk_points = 1000;
  stream_visible_mask_files(dir.file("s.ply"), cams, s, bits, MaskFileFormat::bits, stream);
  stream_visible_mask_files(dir.file("s.ply"), cams, s, text, MaskFileFormat::text, stream);
  for (std::size_t k = 0; k < cams.size(); ++k) {
    EXPECT_EQ(read_mask_file(text[k]), ref.masks[k]);
    const std::string packed = test::read_text(bits[k]);
    ASSERT_EQ(packed.size(), (cloud.size() + 7) / 8);
    std::vector<std::uint8_t> unpacked(cloud.size());
    for (std::size_t i = 0; i < cloud.size(); ++i) unpacked[i] = (static_cast<unsigned char>(packed[i / 8]) >> (i % 8)) & 1;
    EXPECT_EQ(unpacked, ref.masks[k]);
  }
  // A bad record half-way: an error, and neither a mask file nor a temporary left behind.
  TempDir out;
  test::write_ply_with_a_bad_vertex(out.file("bad.ply"), cloud, 2500);
  const std::vector<std::string> outputs{out.file("m.bits")};
  try {
    stream_visible_mask_files(out.file("bad.ply"), std::span(cams).first(1), s, outputs, MaskFileFormat::bits, stream);
    ADD_FAILURE() << "a coordinate beyond the float range was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("2500"), std::string::npos) << e.what();
  }
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(out.path())) files += entry.path().filename() != "bad.ply";
  EXPECT_EQ(files, 0u);
  // The input as an output is refused before any work.
  const std::vector<std::string> onto_input{dir.file("s.ply")};
  EXPECT_THROW(stream_visible_mask_files(dir.file("s.ply"), std::span(cams).first(1), s, onto_input, MaskFileFormat::bits), Error);
  EXPECT_EQ(read_point_cloud(dir.file("s.ply")).size(), cloud.size());
}

TEST(StreamVisibleMasks, RefusesWhatItCannotDo) {
  TempDir dir;
  const PointCloud cloud = test::random_sphere({0, 0, 0}, 1, 100, 2);
  write_ply(dir.file("s.ply"), cloud);
  write_xyz(dir.file("s.xyz"), cloud);
  const std::vector<Camera> cams = cameras_around(cloud, 32);
  CollectedMasks got;
  const VisibilitySettings pixel = test::pixel_mode();
  StreamPart odd;
  odd.first = 3;
  EXPECT_THROW(stream_visible_masks(dir.file("s.ply"), cams, pixel, got.sink(cams.size(), 100), {}, odd), Error);
  StreamPart split;
  split.end = 50;
  EXPECT_THROW(stream_visible_masks(dir.file("s.xyz"), cams, pixel, got.sink(cams.size(), 100), {}, split), Error);
  // A header claiming 2^32 - 1 points (a sparse file that holds them): refused before reading.
  const std::string big = dir.file("big.ply");
  test::write_text(big, "ply\nformat binary_little_endian 1.0\nelement vertex 4294967295\nproperty float x\n"
                        "property float y\nproperty float z\nend_header\n");
  std::filesystem::resize_file(big, std::filesystem::file_size(big) + 4294967295ull * 12);
  try {
    stream_visible_masks(big, cams, pixel, got.sink(cams.size(), 0));
    ADD_FAILURE() << "2^32 - 1 points accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_argument);
    EXPECT_NE(std::string(e.what()).find("2^32"), std::string::npos) << e.what();
  }
  VisibilitySettings bad = pixel;
  bad.window.k = -1;
  EXPECT_THROW(stream_visible_masks(dir.file("s.ply"), cams, bad, got.sink(cams.size(), 100)), Error);
}

}  // namespace
}  // namespace pointvis
