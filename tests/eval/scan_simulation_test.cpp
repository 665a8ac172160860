// The scan simulations and real-frame readers of scan_simulation.h on scenes whose answer is known
// by construction: a LiDAR station above a ground square (every downward ray hits it, at the
// range h / sin|elevation|), a camera facing a plane (depth constant, points back on the plane),
// a plane behind a square occluder (labels by similar triangles), hand-made trajectory files and
// 16-bit PNGs.
#include "pointvis/scan_simulation.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>

#include "pointvis/error.h"
#include "pointvis/render.h"
#include "test_support.h"

namespace pointvis {
namespace {

void add_quad(Mesh& mesh, Vec3f a, Vec3f b, Vec3f c, Vec3f d) {
  const auto base = static_cast<std::uint32_t>(mesh.positions.size());
  for (Vec3f p : {a, b, c, d}) mesh.positions.push_back(p);
  mesh.triangles.push_back({base, base + 1, base + 2});
  mesh.triangles.push_back({base, base + 2, base + 3});
}

/// The square |x|, |z| <= half at height y (a floor, y up).
Mesh floor_square(float half, float y = 0) {
  Mesh m;
  add_quad(m, {-half, y, -half}, {half, y, -half}, {half, y, half}, {-half, y, half});
  return m;
}

/// The square |x|, |y| <= half in the plane z.
void add_wall(Mesh& m, float half, float z) { add_quad(m, {-half, -half, z}, {half, -half, z}, {half, half, z}, {-half, half, z}); }

Camera camera_at_origin_looking_down_z(int w, int h, double f) {
  return make_pinhole_camera(w, h, f, f, w / 2.0, h / 2.0, {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1});
}

TEST(LidarScan, EveryDownwardRayHitsTheFloorAtItsRange) {
  const RayCaster floor(floor_square(100));
  LidarScanSettings s;
  s.stations = {{0, 2, 0}};
  s.azimuth_step_deg = 1;
  s.elevation_step_deg = 5;
  s.min_elevation_deg = -80;
  s.max_elevation_deg = 30;  // the lines above the horizon meet nothing
  const ScanPoints scan = simulate_lidar_scan(floor, s);
  // Lines at -80, -75, ..., -5 hit (16 of them), 360 points each; 0 and above miss.
  ASSERT_EQ(scan.cloud.size(), 16u * 360u);
  ASSERT_EQ(scan.surface.size(), scan.cloud.size());
  EXPECT_TRUE(scan.cloud.normals.empty());
  ASSERT_EQ(scan.sensor_positions.size(), 1u);
  for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
    EXPECT_NEAR(scan.surface[i].y, 0, 1e-5);
    EXPECT_EQ(scan.cloud.positions[i], scan.surface[i]);  // no noise asked for
    EXPECT_EQ(scan.sensor[i], 0u);
  }
  // Scan-line anisotropy: on the line at -45 degrees (range 2 sqrt 2, horizontal distance 2),
  // neighbours along the line are 2 * 2 pi / 360 apart, lines 5 degrees apart in elevation.
  const std::size_t line45 = 7;  // -80 + 7 * 5
  const Vec3f a = scan.surface[line45 * 360], b = scan.surface[line45 * 360 + 1];
  EXPECT_NEAR(length(to_double(b - a)), 2 * 2 * std::sin(std::numbers::pi / 360), 1e-4);
}

TEST(LidarScan, RangeNoiseHasTheRequestedSpreadAlongTheRay) {
  const RayCaster floor(floor_square(100));
  LidarScanSettings s;
  s.stations = {{0, 2, 0}, {1, 3, 1}};
  s.azimuth_step_deg = 0.5;
  s.min_elevation_deg = -60;
  s.max_elevation_deg = -20;
  s.range_noise = 0.01;
  const ScanPoints scan = simulate_lidar_scan(floor, s);
  ASSERT_GT(scan.cloud.size(), 10000u);
  double sum = 0, sum2 = 0;
  for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
    const Vec3d station = scan.sensor_positions[scan.sensor[i]];
    const double error = length(to_double(scan.cloud.positions[i]) - station) - length(to_double(scan.surface[i]) - station);
    sum += error;
    sum2 += error * error;
  }
  const double n = static_cast<double>(scan.cloud.size());
  EXPECT_NEAR(sum / n, 0, 5e-4);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.01, 5e-4);
  EXPECT_EQ(scan.sensor.back(), 1u);
}

TEST(LidarScan, RejectsBadSettings) {
  const RayCaster floor(floor_square(1));
  LidarScanSettings s;
  EXPECT_THROW(simulate_lidar_scan(floor, s), Error);  // no station
  s.stations = {{0, 1, 0}};
  s.azimuth_step_deg = 0;
  EXPECT_THROW(simulate_lidar_scan(floor, s), Error);
  s.azimuth_step_deg = 1;
  s.range_noise = -1;
  EXPECT_THROW(simulate_lidar_scan(floor, s), Error);
}

TEST(DepthImages, RenderedDepthOfAFacingPlaneIsItsDistanceAndFusesBackOntoIt) {
  Mesh wall;
  add_wall(wall, 10, 3);
  const RayCaster scene(wall);
  const Camera camera = camera_at_origin_looking_down_z(64, 48, 50);
  const DepthImage image = render_depth(scene, camera);
  ASSERT_EQ(image.depth.size(), 64u * 48u);
  for (float z : image.depth) EXPECT_NEAR(z, 3, 1e-5);
  const DepthImage images[] = {image};
  const Camera cameras[] = {camera};
  const ScanPoints fused = fuse_depth_images(images, cameras, 2);
  ASSERT_EQ(fused.cloud.size(), 32u * 24u);
  for (const Vec3f& p : fused.cloud.positions) EXPECT_NEAR(p.z, 3, 1e-5);
  // Pixel (0, 0)'s centre: u = 0.5 -> x = (0.5 - 32) * 3 / 50.
  EXPECT_NEAR(fused.cloud.positions[0].x, (0.5 - 32) * 3 / 50, 1e-5);
  EXPECT_THROW(fuse_depth_images(images, cameras, 0), Error);
}

TEST(DepthImages, LabelsSeparateTheVisibleTheHiddenAndTheUnscored) {
  // A wall at z = 4 seen by a camera whose depth image holds a square occluder at z = 2 over the
  // central pixels (|u - 32| < 8) and no depth in the top row.
  const Camera camera = camera_at_origin_looking_down_z(64, 64, 64);
  DepthImage image{64, 64, std::vector<float>(64 * 64, 4.0f)};
  for (int y = 0; y < 64; ++y)
    for (int x = 24; x < 40; ++x) image.depth[static_cast<std::size_t>(y * 64 + x)] = 2.0f;
  for (int x = 0; x < 64; ++x) image.depth[static_cast<std::size_t>(x)] = 0;
  auto at = [&](double u, double v, double z) { return to_float(unproject(camera, u, v, z)); };
  const std::vector<Vec3f> points = {
      at(10.5, 20.5, 4.0),    // on the wall where the sensor sees it: visible
      at(30.5, 20.5, 4.0),    // on the wall behind the occluder: hidden
      at(30.5, 20.5, 2.001),  // on the occluder: visible
      at(10.5, 20.5, 3.0),    // in front of the measured wall: unscored
      at(10.5, 0.5, 4.0),     // in the row without depth: unscored
      {100, 0, 4},            // outside the image: unscored
  };
  DepthNoiseModel noise;
  noise.quadratic = 0.001;
  const auto labels = depth_image_labels(camera, image, points, noise, 3);
  EXPECT_EQ(labels, (std::vector<std::uint8_t>{kLabelVisible, kLabelHidden, kLabelVisible, kLabelUnscored,
                                               kLabelUnscored, kLabelUnscored}));
  // The band is 3 sqrt 2 sigma(D): at D = 4, sigma = 0.016, band = 0.0679.
  const std::vector<Vec3f> edge = {at(10.5, 20.5, 4.06), at(10.5, 20.5, 4.08)};
  EXPECT_EQ(depth_image_labels(camera, image, edge, noise, 3), (std::vector<std::uint8_t>{kLabelVisible, kLabelHidden}));
  DepthImage wrong{32, 32, std::vector<float>(32 * 32, 1.0f)};
  EXPECT_THROW(depth_image_labels(camera, wrong, points, noise), Error);
}

TEST(FusedScan, DriftStartsAtZeroAndGrowsFrameByFrame) {
  const Camera camera = camera_at_origin_looking_down_z(32, 32, 32);
  FusedScanSettings s;
  s.drift_rotation_deg = 0.5;
  s.drift_translation = 0.01;
  const Camera first = drifted_camera(camera, 0, s);
  EXPECT_EQ(first.world_to_camera, camera.world_to_camera);
  double previous = 0;
  double at_16 = 0;
  for (std::size_t k : {1u, 4u, 16u}) {
    const Camera c = drifted_camera(camera, k, s);
    EXPECT_NO_THROW(validate_camera(c));  // still a rigid motion
    const double moved = length(eye_position(c) - eye_position(camera));
    EXPECT_GT(moved, 0);
    previous = moved;
    if (k == 16) at_16 = moved;
  }
  EXPECT_GT(previous, 0);
  // A random walk of 16 steps of sigma 0.01 per axis: typically 0.01 sqrt(3 * 16) = 0.07.
  EXPECT_LT(at_16, 0.3);
  FusedScanSettings none = s;
  none.drift_rotation_deg = none.drift_translation = 0;
  EXPECT_EQ(drifted_camera(camera, 9, none).world_to_camera, camera.world_to_camera);
}

TEST(FusedScan, WithoutNoiseOrDriftThePointsAreTheTrueHits) {
  Mesh wall;
  add_wall(wall, 10, 3);
  const RayCaster scene(wall);
  const Camera frames[] = {camera_at_origin_looking_down_z(32, 24, 30), camera_at_origin_looking_down_z(32, 24, 20)};
  FusedScanSettings s;
  s.noise = {0, 0};
  s.drift_rotation_deg = s.drift_translation = 0;
  s.stride = 1;
  const ScanPoints scan = simulate_fused_scan(scene, frames, s);
  ASSERT_EQ(scan.cloud.size(), 2u * 32u * 24u);
  for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
    EXPECT_EQ(scan.cloud.positions[i], scan.surface[i]);
    EXPECT_NEAR(scan.surface[i].z, 3, 1e-5);
  }
  // With noise sigma = 0.01 z^2 the spread along the ray at z = 3 is 0.09.
  s.noise = {0.01, 0};
  const ScanPoints noisy = simulate_fused_scan(scene, frames, s);
  double sum2 = 0;
  for (std::size_t i = 0; i < noisy.cloud.size(); ++i) sum2 += std::pow(noisy.cloud.positions[i].z - 3.0, 2);
  EXPECT_NEAR(std::sqrt(sum2 / static_cast<double>(noisy.cloud.size())), 0.09, 0.01);
}

// ---- files ----------------------------------------------------------------------------------------

std::uint32_t crc32(const std::vector<std::uint8_t>& bytes, std::size_t begin) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = begin; i < bytes.size(); ++i) {
    c ^= bytes[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

void put32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<std::uint8_t>(v >> s));
}

void chunk(std::vector<std::uint8_t>& png, const char* type, const std::vector<std::uint8_t>& data) {
  put32(png, static_cast<std::uint32_t>(data.size()));
  const std::size_t start = png.size();
  png.insert(png.end(), type, type + 4);
  png.insert(png.end(), data.begin(), data.end());
  put32(png, crc32(png, start));
}

/// A 16-bit greyscale PNG, its zlib stream made of one stored (uncompressed) deflate block.
std::vector<std::uint8_t> grey16_png(int w, int h, const std::vector<std::uint16_t>& values) {
  std::vector<std::uint8_t> raw;
  for (int y = 0; y < h; ++y) {
    raw.push_back(0);  // filter: none
    for (int x = 0; x < w; ++x) {
      const std::uint16_t v = values[static_cast<std::size_t>(y * w + x)];
      raw.push_back(static_cast<std::uint8_t>(v >> 8));
      raw.push_back(static_cast<std::uint8_t>(v & 0xFF));
    }
  }
  std::vector<std::uint8_t> z = {0x78, 0x01, 0x01};  // zlib header, final stored block
  const auto len = static_cast<std::uint16_t>(raw.size());
  for (const int v : {len & 0xFF, len >> 8, ~len & 0xFF, (~len >> 8) & 0xFF}) z.push_back(static_cast<std::uint8_t>(v));
  z.insert(z.end(), raw.begin(), raw.end());
  std::uint32_t a = 1, b = 0;
  for (std::uint8_t c : raw) {
    a = (a + c) % 65521;
    b = (b + a) % 65521;
  }
  put32(z, (b << 16) | a);
  std::vector<std::uint8_t> png = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  std::vector<std::uint8_t> ihdr;
  put32(ihdr, static_cast<std::uint32_t>(w));
  put32(ihdr, static_cast<std::uint32_t>(h));
  for (const int v : {16, 0, 0, 0, 0}) ihdr.push_back(static_cast<std::uint8_t>(v));  // 16 bits, grey, deflate, filters, no interlace
  chunk(png, "IHDR", ihdr);
  chunk(png, "IDAT", z);
  chunk(png, "IEND", {});
  return png;
}

TEST(DepthImages, ReadsSixteenBitPngsAndRefusesOthers) {
  test::TempDir dir;
  test::write_bytes(dir.file("d.png"), grey16_png(3, 2, {0, 1000, 2702, 65535, 1, 500}));
  const DepthImage image = read_depth_png(dir.file("d.png"), 0.001);
  ASSERT_EQ(image.width, 3);
  ASSERT_EQ(image.height, 2);
  const std::vector<float> expected = {0.0f, 1.0f, 2.702f, 65.535f, 0.001f, 0.5f};
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_NEAR(image.depth[i], expected[i], 1e-6);
  Image rgb;
  rgb.width = rgb.height = 2;
  rgb.rgb.assign(12, 7);
  write_png(dir.file("rgb.png"), rgb);
  try {
    read_depth_png(dir.file("rgb.png"), 0.001);
    FAIL() << "an 8-bit PNG was read as depth";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("rgb.png"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("16-bit"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_depth_png(dir.file("missing.png"), 0.001), Error);
}

TEST(DepthImages, TrajectoryLogPosesBecomeCamerasWithTheirInverse) {
  test::TempDir dir;
  // Frame 1: camera-to-world = rotation by 90 degrees about y, eye at (1, 2, 3); its rotation is
  // rounded to 1e-4 as real files are.
  test::write_text(dir.file("t.log"),
                   "0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n"
                   "1 1 2\n0.00005 0 1.00008 1\n0 1 0 2\n-1 0 0.00005 3\n0 0 0 1\n");
  const Camera intrinsics = camera_at_origin_looking_down_z(64, 48, 50);
  const std::vector<Camera> cameras = read_trajectory_log(dir.file("t.log"), intrinsics);
  ASSERT_EQ(cameras.size(), 2u);
  EXPECT_EQ(cameras[0].world_to_camera, intrinsics.world_to_camera);
  const Vec3d eye = eye_position(cameras[1]);
  EXPECT_NEAR(eye.x, 1, 1e-9);
  EXPECT_NEAR(eye.y, 2, 1e-9);
  EXPECT_NEAR(eye.z, 3, 1e-9);
  // The camera's +z (forward) is the pose's third column: world +x.
  const Vec3d forward = view_direction(cameras[1]);
  EXPECT_NEAR(forward.x, 1, 1e-3);
  EXPECT_EQ(cameras[1].fx, 50);

  test::write_text(dir.file("bad.log"), "0 0 1\n1 0 0 0\n0 1 0 0\n");
  try {
    read_trajectory_log(dir.file("bad.log"), intrinsics);
    FAIL() << "a truncated pose was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.log"), std::string::npos) << e.what();
  }
  test::write_text(dir.file("scaled.log"), "0 0 1\n2 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  EXPECT_THROW(read_trajectory_log(dir.file("scaled.log"), intrinsics), Error);
}

TEST(ScanCase, RealFramesLoadWithDepthTruthAndBadFilesNameTheirKey) {
  const ScanCase c = load_scan_case(test::data_path("../bench/accuracy/cases/real-rgbd.json"));
  EXPECT_FALSE(c.scene.has_value());
  ASSERT_EQ(c.views.size(), 2u);
  ASSERT_EQ(c.labels.size(), 2u);
  EXPECT_EQ(c.labels[0].size(), c.points.cloud.size());
  EXPECT_TRUE(c.points.surface.empty());
  EXPECT_EQ(c.points.sensor_positions.size(), 3u);
  std::size_t visible = 0;
  for (std::uint8_t l : c.labels[0]) visible += l == kLabelVisible;
  EXPECT_GT(visible, c.points.cloud.size() / 2);  // neighbouring frames see mostly the same surfaces

  test::TempDir dir;
  test::write_text(dir.file("case.json"), R"({"kind": "lidar", "stations": [[0, 1]]})");
  try {
    load_scan_case(dir.file("case.json"));
    FAIL() << "a case without a mesh was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("mesh"), std::string::npos) << e.what();
  }
  test::write_text(dir.file("kind.json"), R"({"kind": "sonar"})");
  EXPECT_THROW(load_scan_case(dir.file("kind.json")), Error);
}

}  // namespace
}  // namespace pointvis
