// The viewer's request handlers, without a socket: every route, the answers a page relies on, and
// malformed requests (which must get a 4xx, never an exception).
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <utility>
#include <nlohmann/json.hpp>

#include "pointvis/eval.h"
#include "pointvis/io.h"
#include "pointvis/pipeline.h"
#include "pointvis/scan_io.h"
#include "pointvis/viewer.h"
#include "test_support.h"
#include "viewer_scenes.h"

namespace pointvis {
namespace {

ViewerScene scene_of(const PointCloud& cloud, std::vector<ViewerCamera> cameras = {},
                     std::span<const std::uint8_t> mask = {}, std::span<const std::uint32_t> counts = {},
                     bool measure_noise = true) {
  ViewerSources sources;
  sources.measure_noise = measure_noise;
  sources.cloud_path = "scene.ply";
  sources.first_level_points = 4096;
  return make_viewer_scene(cloud, std::move(cameras), mask, counts, sources);
}

ViewerResponse get(const ViewerScene& scene, ViewerWorkspace& ws, const std::string& path) {
  return handle_viewer_request(scene, ws, {"GET", path, {}});
}

std::vector<std::uint8_t> bits_of(const ViewerResponse& r, std::size_t n) {
  return unpack_mask_bits(std::as_bytes(std::span(r.body.data(), r.body.size())), n, "response");
}

TEST(ViewerRequests, LiveVisibilityHidesTheWallBehindTheSphereAndOnlyThat) {
  const test::SphereWall s = test::sphere_in_front_of_wall();
  const ViewerScene scene = scene_of(s.cloud);
  ViewerWorkspace ws;
  const ViewerResponse r = handle_viewer_request(scene, ws, {"POST", "/api/visibility", camera_to_json(s.camera)});
  ASSERT_EQ(r.status, 200) << r.body;
  ASSERT_EQ(r.body.size(), (s.cloud.size() + 7) / 8);
  const std::vector<std::uint8_t> mask = bits_of(r, s.cloud.size());
  std::size_t visible = 0;
  for (std::uint8_t v : mask) visible += v;
  EXPECT_EQ(r.headers.at("X-Pointvis-Visible"), std::to_string(visible));
  EXPECT_GT(std::stod(r.headers.at("X-Pointvis-Ms")), 0.0);

  // Wall points clearly behind the sphere (the line of sight passes 2 spacings inside it) are hidden;
  // wall points clearly beside it (2 spacings outside, and inside the image) are visible.
  const Vec3d eye = eye_position(s.camera);
  const double margin = 2 * scene.point_spacing;
  std::size_t shadow = 0, shadow_hidden = 0, lit = 0, lit_visible = 0;
  for (std::size_t j = 0; j < scene.positions.size(); ++j) {
    if (scene.order[j] >= s.wall_points) continue;
    if (pixel_of(s.camera, to_double(scene.positions[j])) < 0) continue;
    const double clearance = test::sight_line_clearance(s, eye, to_double(scene.positions[j]));
    if (clearance < -margin) ++shadow, shadow_hidden += !mask[j];
    if (clearance > margin) ++lit, lit_visible += mask[j];
  }
  ASSERT_GT(shadow, 1000u);
  ASSERT_GT(lit, 10000u);
  EXPECT_EQ(shadow_hidden, shadow);
  EXPECT_EQ(lit_visible, lit);

  // The same answer as the library's fast path on the cloud in its file order (what `pointvis
  // visible` computes), point for point.
  VisibilitySettings settings;
  settings.mode = VisibilityMode::surface;
  settings.point_spacing = estimate_point_spacing(s.cloud.positions);
  std::vector<std::uint8_t> direct(s.cloud.size());
  VisibilityScratch scratch;
  compute_visible_mask(s.camera, view(s.cloud), settings, direct, scratch);
  std::size_t differ = 0;
  for (std::size_t j = 0; j < mask.size(); ++j) differ += mask[j] != direct[scene.order[j]];
  EXPECT_EQ(differ, 0u);
}

// The live mask of `camera` on `cloud` against compute_visible_masks's for that camera
// alone, in the scene's progressive order: how many entries differ, and how many are visible.
std::pair<std::size_t, std::size_t> live_against_pipeline(const ViewerScene& scene, const PointCloud& cloud,
                                                          const Camera& camera, VisibleMasksSettings settings = {}) {
  ViewerWorkspace ws;
  const ViewerResponse live = handle_viewer_request(scene, ws, {"POST", "/api/visibility", camera_to_json(camera)});
  EXPECT_EQ(live.status, 200) << live.body;
  const std::vector<std::uint8_t> mask = bits_of(live, cloud.size());
  std::vector<std::uint8_t> expected;
  compute_visible_masks(view(cloud), {&camera, 1}, settings, [&](const VisibleView& v) {
    expected.assign(v.visible.begin(), v.visible.end());
  }).rethrow_if_failed();
  EXPECT_EQ(expected.size(), mask.size());
  std::size_t differ = 0, visible = 0;
  for (std::size_t j = 0; j < mask.size() && j < expected.size(); ++j) {
    differ += mask[j] != expected[scene.order[j]];
    visible += mask[j];
  }
  EXPECT_EQ(live.headers.at("X-Pointvis-Visible"), std::to_string(visible));
  return {differ, visible};
}

// A noisy cloud without normals, which the estimate moves onto its surface (CloudNormals::
// positions): the live mask runs on the moved positions with the neighbours' majority, as
// `pointvis visible` does.
TEST(ViewerRequests, ANoisyCloudsLiveMaskIsThePipelinesToo) {
  PointCloud noisy = test::random_sphere({0, 0, 0}, 1, 40000, 5);
  noisy.normals.clear();
  std::mt19937_64 random(6);
  std::normal_distribution<float> noise(0, 0.03f);
  for (Vec3f& p : noisy.positions) p = p + Vec3f{noise(random), noise(random), noise(random)};
  const Camera camera = test::look_at({0.3, 0.2, 4}, {0, 0, 0}, 256, 256);
  const ViewerScene scene = scene_of(noisy, {{"camera 0", camera, {}}});
  ASSERT_TRUE(scene.normals_estimate);
  ASSERT_EQ(scene.normals_estimate->positions.size(), noisy.size());  // the noise rule moved them
  const auto [differ, visible] = live_against_pipeline(scene, noisy, camera);
  EXPECT_EQ(differ, 0u);
  EXPECT_GT(visible, 10000u);
}

// The same noisy sphere with its exact normals: `pointvis visible` measures it as a cloud without
// normals (VisibleMasksSettings::noise_follows_cloud) and keeps the normals; so does the live mask.
TEST(ViewerRequests, ANoisyCloudWithNormalsLiveMaskIsThePipelinesToo) {
  PointCloud noisy = test::random_sphere({0, 0, 0}, 1, 40000, 5);
  std::mt19937_64 random(6);
  std::normal_distribution<float> noise(0, 0.03f);
  for (Vec3f& p : noisy.positions) p = p + Vec3f{noise(random), noise(random), noise(random)};
  ASSERT_TRUE(noisy.has_normals());
  const Camera camera = test::look_at({0.3, 0.2, 4}, {0, 0, 0}, 256, 256);
  const ViewerScene scene = scene_of(noisy, {{"camera 0", camera, {}}});
  EXPECT_FALSE(scene.normals_estimated);
  ASSERT_TRUE(scene.normals_estimate);
  ASSERT_EQ(scene.normals_estimate->positions.size(), noisy.size());
  ASSERT_EQ(scene.input_normals.size(), noisy.size());
  const auto [differ, visible] = live_against_pipeline(scene, noisy, camera);
  EXPECT_EQ(differ, 0u);
  EXPECT_GT(visible, 10000u);
  // `pointvis view --no-measure-noise`: taken as given, as `pointvis visible --no-measure-noise`.
  const ViewerScene given = scene_of(noisy, {{"camera 0", camera, {}}}, {}, {}, false);
  EXPECT_FALSE(given.normals_estimate);
  EXPECT_TRUE(given.input_normals.empty());
  VisibleMasksSettings as_given;
  as_given.noise_follows_cloud = false;
  const auto [given_differ, given_visible] = live_against_pipeline(given, noisy, camera, as_given);
  EXPECT_EQ(given_differ, 0u);
  EXPECT_GT(given_visible, 10000u);
  EXPECT_GT(live_against_pipeline(given, noisy, camera).first, 100u) << "measuring the noise changes the mask";
}

// A cloud with its own normals, sampled unevenly (a sheet 10x sparser than the wall behind it):
// the live mask follows each point's spacing as `pointvis visible` does
// (VisibleMasksSettings::spacing_follows_density), point for point.
TEST(ViewerRequests, AnUnevenlySampledCloudsLiveMaskIsThePipelinesToo) {
  std::mt19937 random(8);
  std::uniform_real_distribution<float> wide(-1, 1), narrow(-0.6f, 0.6f);
  PointCloud cloud;
  for (int i = 0; i < 40000; ++i) cloud.positions.push_back({wide(random), wide(random), 0});
  for (int i = 0; i < 1800; ++i) cloud.positions.push_back({narrow(random), narrow(random), 0.5f});
  cloud.normals.assign(cloud.size(), Vec3f{0, 0, 1});
  const Camera camera = test::look_at({0, 0, 3}, {0, 0, 0}, 256, 256);
  const ViewerScene scene = scene_of(cloud, {{"camera 0", camera, {}}});
  ASSERT_TRUE(scene.point_spacings);
  EXPECT_EQ(scene.point_spacings->size(), cloud.size());
  const auto [differ, visible] = live_against_pipeline(scene, cloud, camera);
  EXPECT_EQ(differ, 0u);
  EXPECT_GT(visible, 10000u);
}

// A cloud without normals: the live mask is `pointvis visible`'s (compute_visible_masks for that
// camera alone: the estimate turned by the view's own votes, the tolerance following the cloud's
// thickness and spacing), point for point, and so is a computed camera mask; before, the page
// ran the fast path on normals turned once for the scene's cameras.
TEST(ViewerRequests, WithoutNormalsTheLiveMaskIsThePipelinesForThatView) {
  test::SphereWall s = test::sphere_in_front_of_wall();
  s.cloud.normals.clear();
  const ViewerScene scene = scene_of(s.cloud, {{"camera 0", s.camera, {}}});
  ASSERT_TRUE(scene.normals_estimated);
  const auto [differ, visible] = live_against_pipeline(scene, s.cloud, s.camera);
  EXPECT_EQ(differ, 0u);
  EXPECT_GT(visible, 1000u);
  ViewerWorkspace ws;
  EXPECT_EQ(get(scene, ws, "/api/cameras/0/mask").body,
            handle_viewer_request(scene, ws, {"POST", "/api/visibility", camera_to_json(s.camera)}).body);
}

TEST(ViewerRequests, ChunksCarryTheCloudInProgressiveOrder) {
  const test::SphereWall s = test::sphere_in_front_of_wall();
  const ViewerScene scene = scene_of(s.cloud);
  ViewerWorkspace ws;
  const nlohmann::json j = nlohmann::json::parse(get(scene, ws, "/api/scene").body);
  EXPECT_EQ(j["points"], s.cloud.size());
  EXPECT_TRUE(j["has_colors"]);
  EXPECT_TRUE(j["has_normals"]);
  ASSERT_EQ(j["chunks"].size(), scene.chunk_begin.size() - 1);
  std::size_t total = 0;
  for (std::size_t k = 0; k < j["chunks"].size(); ++k) {
    const std::size_t begin = j["chunks"][k]["begin"], count = j["chunks"][k]["count"];
    EXPECT_EQ(begin, total);
    total += count;
    const std::string p = get(scene, ws, "/api/points/" + std::to_string(k) + "/positions").body;
    const std::string c = get(scene, ws, "/api/points/" + std::to_string(k) + "/colors").body;
    const std::string n = get(scene, ws, "/api/points/" + std::to_string(k) + "/normals").body;
    ASSERT_EQ(p.size(), 12 * count);
    ASSERT_EQ(c.size(), 3 * count);
    ASSERT_EQ(n.size(), 3 * count);
    for (std::size_t i = 0; i < count; ++i) {
      const std::uint32_t input = scene.order[begin + i];
      float xyz[3];
      std::memcpy(xyz, p.data() + 12 * i, 12);
      ASSERT_EQ(xyz[0], s.cloud.positions[input].x);
      ASSERT_EQ(xyz[2], s.cloud.positions[input].z);
      ASSERT_EQ(static_cast<unsigned char>(c[3 * i]), s.cloud.colors[input].r);
      // Normals as int8: the unit normal times 127, rounded.
      const Vec3f nf = normalize(s.cloud.normals[input]);
      ASSERT_NEAR(static_cast<signed char>(n[3 * i + 2]), nf.z * 127, 0.5 + 1e-3);
    }
  }
  EXPECT_EQ(total, s.cloud.size());
  // Level 0 is a subsample of the whole scene: wall and sphere both.
  std::size_t wall_first = 0;
  for (std::size_t p = 0; p < scene.chunk_begin[1]; ++p) wall_first += scene.order[p] < s.wall_points;
  EXPECT_GT(wall_first, 0u);
  EXPECT_LT(wall_first, scene.chunk_begin[1]);
}

TEST(ViewerScene, StagesPublishTheCoarseLevelFirstThenThePointsThenTheNormals) {
  test::SphereWall s = test::sphere_in_front_of_wall();
  s.cloud.normals.clear();  // so that the normals are estimated: the stage the page must not wait for
  ViewerSources sources;
  sources.cloud_path = "scene.ply";
  sources.first_level_points = 4096;
  std::vector<ViewerScene> stages;
  const ViewerScene done = make_viewer_scene(s.cloud, {{"camera 0", s.camera, {}}}, {}, {}, sources,
                                             [&](const ViewerScene& stage) { stages.push_back(stage); });
  ASSERT_EQ(stages.size(), 2u);
  const ViewerScene& coarse = stages[0];
  const ViewerScene& points = stages[1];
  EXPECT_EQ(coarse.stage, ViewerStage::coarse);
  EXPECT_EQ(points.stage, ViewerStage::points);
  EXPECT_EQ(done.stage, ViewerStage::complete);
  // The coarse stage is the final scene's first chunk, and only that: ceil(45600 / 12) points.
  const std::size_t first = (s.cloud.size() + 11) / 12;
  ASSERT_EQ(coarse.chunk_begin, (std::vector<std::size_t>{0, first}));
  ASSERT_EQ(done.chunk_begin[1], first);
  ASSERT_EQ(coarse.positions.size(), first);
  EXPECT_EQ(coarse.input_points, s.cloud.size());
  for (std::size_t j = 0; j < first; ++j) {
    ASSERT_EQ(coarse.order[j], done.order[j]);
    ASSERT_EQ(coarse.positions[j].x, done.positions[j].x);
    ASSERT_EQ(coarse.colors[j].r, done.colors[j].r);
  }
  // The coarse spacing (for the splats) is the level's, scaled to the whole cloud: near the estimate.
  EXPECT_GT(coarse.point_spacing, 0.5 * done.point_spacing);
  EXPECT_LT(coarse.point_spacing, 2 * done.point_spacing);
  EXPECT_TRUE(coarse.normals.empty());
  ASSERT_EQ(coarse.cameras.size(), 1u);
  // The points stage has every point, in the final order, without normals yet.
  EXPECT_EQ(points.order, done.order);
  EXPECT_EQ(points.chunk_begin, done.chunk_begin);
  EXPECT_TRUE(points.normals.empty());
  // The normals are the library's choice for this cloud and camera (what `pointvis visible` uses).
  const std::vector<Camera> cams{s.camera};
  const VisibilityNormals expected = normals_for_visibility(s.cloud.positions, {}, true, cams);
  ASSERT_TRUE(done.normals_estimated);
  ASSERT_EQ(done.normals.size(), s.cloud.size());
  for (std::size_t j = 0; j < done.order.size(); ++j) {
    ASSERT_EQ(done.normals[j].x, expected.normals[done.order[j]].x) << j;
    ASSERT_EQ(done.normals[j].z, expected.normals[done.order[j]].z) << j;
  }

  // What the server answers from each stage.
  ViewerWorkspace ws;
  nlohmann::json j = nlohmann::json::parse(get(coarse, ws, "/api/scene").body);
  EXPECT_EQ(j["stage"], "coarse");
  EXPECT_EQ(j["points"], s.cloud.size());
  EXPECT_EQ(j["chunks"].size(), 1u);
  EXPECT_FALSE(j["live_visibility"]);
  EXPECT_EQ(get(coarse, ws, "/api/points/0/positions").body.size(), 12 * first);
  EXPECT_EQ(get(coarse, ws, "/api/points/1/positions").status, 404);
  const std::string camera = camera_to_json(s.camera);
  EXPECT_EQ(handle_viewer_request(coarse, ws, {"POST", "/api/visibility", camera}).status, 503);
  EXPECT_EQ(handle_viewer_request(points, ws, {"POST", "/api/visibility", camera}).status, 503);
  EXPECT_EQ(get(points, ws, "/api/cameras/0/mask").status, 503);
  EXPECT_EQ(nlohmann::json::parse(get(points, ws, "/api/scene").body)["stage"], "points");
  j = nlohmann::json::parse(get(done, ws, "/api/scene").body);
  EXPECT_EQ(j["stage"], "complete");
  EXPECT_TRUE(j["live_visibility"]);
  EXPECT_EQ(handle_viewer_request(done, ws, {"POST", "/api/visibility", camera}).status, 200);

  // A cloud with normals of its own has no points stage: nothing slow comes after the order.
  std::size_t calls = 0;
  const test::SphereWall with_normals = test::sphere_in_front_of_wall();
  make_viewer_scene(with_normals.cloud, {}, {}, {}, sources, [&](const ViewerScene&) { ++calls; });
  EXPECT_EQ(calls, 1u);
}

TEST(ViewerScene, TheCoarseStageReadStraightFromTheFileIsTheWholeReadsFirstChunk) {
  test::TempDir dir;
  test::SphereWall s = test::sphere_in_front_of_wall();
  ViewerSources sources;
  const std::vector<ViewerCamera> cameras{{"camera 0", s.camera, {}}};
  // Binary PLY of floats, and a georeferenced LAS (its origin from the header, which the whole read
  // confirms).
  PointCloud geo = s.cloud;
  geo.origin = {651000, 4810000, 120};
  write_ply(dir.file("cloud.ply"), s.cloud);
  write_las(dir.file("cloud.las"), geo);
  // 512 points: picks 90 records apart, read in blocks; 8: 5,700 apart, one read each.
  for (const auto& [name, first_level] : {std::pair<std::string, std::size_t>{"cloud.ply", 512}, {"cloud.las", 512},
                                          {"cloud.ply", 8}, {"cloud.las", 8}}) {
    SCOPED_TRACE(name + ", first level of " + std::to_string(first_level));
    sources.cloud_path = dir.file(name);
    sources.first_level_points = first_level;
    const std::optional<ViewerScene> coarse = coarse_viewer_scene_from_file(sources, cameras);
    ASSERT_TRUE(coarse.has_value());
    std::vector<ViewerScene> stages;
    const PointCloud cloud = read_point_cloud(sources.cloud_path);
    make_viewer_scene(cloud, cameras, {}, {}, sources, [&](const ViewerScene& stage) { stages.push_back(stage); });
    ASSERT_FALSE(stages.empty());
    const ViewerScene& whole = stages[0];  // the coarse stage of the whole read
    EXPECT_EQ(coarse->stage, ViewerStage::coarse);
    EXPECT_EQ(coarse->input_points, cloud.size());
    EXPECT_EQ(coarse->origin, cloud.origin);
    EXPECT_EQ(coarse->chunk_begin, whole.chunk_begin);
    EXPECT_EQ(coarse->order, whole.order);
    ASSERT_EQ(coarse->positions.size(), whole.positions.size());
    for (std::size_t j = 0; j < whole.positions.size(); ++j) {
      ASSERT_EQ(coarse->positions[j].x, whole.positions[j].x) << j;
      ASSERT_EQ(coarse->positions[j].z, whole.positions[j].z) << j;
    }
    EXPECT_TRUE(coarse->colors.empty()) << "positions only: colours come with the points stage";
    ASSERT_EQ(coarse->cameras.size(), 1u);
    EXPECT_NEAR(eye_position(coarse->cameras[0].camera).z, eye_position(whole.cameras[0].camera).z, 1e-6);
    EXPECT_GT(coarse->point_spacing, 0.5 * whole.point_spacing);
    EXPECT_LT(coarse->point_spacing, 2 * whole.point_spacing);
  }
  // Where it would not help: a stride under 16 (the whole read is as quick), a text file.
  sources.cloud_path = dir.file("cloud.ply");
  sources.first_level_points = 4096;
  EXPECT_FALSE(coarse_viewer_scene_from_file(sources, cameras).has_value());
  sources.first_level_points = 512;
  write_point_cloud(dir.file("cloud.xyz"), s.cloud);
  sources.cloud_path = dir.file("cloud.xyz");
  EXPECT_FALSE(coarse_viewer_scene_from_file(sources, cameras).has_value());
  // A file the reads cannot read: nullopt, and the whole read reports it.
  test::write_text(dir.file("bad.ply"), "ply\nformat binary_little_endian 1.0\nelement vertex 100000\n"
                                        "property float x\nproperty float y\nproperty float z\nend_header\n");
  sources.cloud_path = dir.file("bad.ply");
  EXPECT_FALSE(coarse_viewer_scene_from_file(sources, cameras).has_value());
}

TEST(ViewerScene, ASlotAnswersBeforeTheFirstStageAndAfterAFailure) {
  ViewerSceneSlot slot;
  ViewerWorkspace ws;
  auto get_slot = [&](const std::string& path) { return handle_viewer_request(slot, ws, {"GET", path, {}}); };
  EXPECT_EQ(nlohmann::json::parse(get_slot("/api/scene").body)["stage"], "reading");
  EXPECT_EQ(get_slot("/").status, 200);
  EXPECT_EQ(get_slot("/viewer.js").status, 200);
  EXPECT_EQ(get_slot("/api/points/0/positions").status, 503);
  EXPECT_EQ(handle_viewer_request(slot, ws, {"POST", "/api/visibility", "{}"}).status, 503);

  const test::SphereWall s = test::sphere_in_front_of_wall();
  slot.publish(std::make_shared<const ViewerScene>(scene_of(s.cloud)));
  EXPECT_EQ(nlohmann::json::parse(get_slot("/api/scene").body)["stage"], "complete");
  slot.fail("ignored: the scene is complete");
  EXPECT_EQ(get_slot("/api/points/0/positions").status, 200);

  ViewerSceneSlot failed;
  failed.fail("scan.ply: line 3: expected a number");
  const ViewerResponse r = handle_viewer_request(failed, ws, {"GET", "/api/scene", {}});
  const nlohmann::json j = nlohmann::json::parse(r.body);
  EXPECT_EQ(j["stage"], "failed");
  EXPECT_EQ(j["error"], "scan.ply: line 3: expected a number");
  EXPECT_EQ(handle_viewer_request(failed, ws, {"GET", "/api/points/0/positions", {}}).status, 500);
  EXPECT_EQ(handle_viewer_request(failed, ws, {"GET", "/index.html", {}}).status, 200);
}

TEST(ViewerRequests, GivenMaskViewCountAndScalarsArePermutedLikeThePoints) {
  const test::SphereWall s = test::sphere_in_front_of_wall();
  std::vector<std::uint8_t> mask(s.cloud.size());
  std::vector<std::uint32_t> counts(s.cloud.size());
  for (std::size_t i = 0; i < mask.size(); ++i) mask[i] = i % 3 == 0, counts[i] = static_cast<std::uint32_t>(i % 7);
  PointCloud cloud = s.cloud;
  cloud.extra.push_back({"intensity", ScalarType::float32, {}});
  for (std::size_t i = 0; i < cloud.size(); ++i) cloud.extra.back().values.push_back(static_cast<double>(i));
  const ViewerScene scene = scene_of(cloud, {}, mask, counts);
  ViewerWorkspace ws;
  const std::vector<std::uint8_t> sent = bits_of(get(scene, ws, "/api/mask"), cloud.size());
  const std::string intensity = get(scene, ws, "/api/scalars/0").body;
  const std::string view_count = get(scene, ws, "/api/scalars/1").body;
  ASSERT_EQ(intensity.size(), 4 * cloud.size());
  for (std::size_t j = 0; j < cloud.size(); ++j) {
    const std::uint32_t i = scene.order[j];
    ASSERT_EQ(sent[j], mask[i]);
    float a, b;
    std::memcpy(&a, intensity.data() + 4 * j, 4);
    std::memcpy(&b, view_count.data() + 4 * j, 4);
    ASSERT_EQ(a, static_cast<float>(i));
    ASSERT_EQ(b, static_cast<float>(counts[i]));
  }
  const nlohmann::json j = nlohmann::json::parse(viewer_scene_json(scene, true));
  EXPECT_EQ(j["scalars"][0]["name"], "intensity");
  EXPECT_EQ(j["scalars"][0]["max"], static_cast<double>(cloud.size() - 1));
  EXPECT_EQ(j["scalars"][1]["name"], "view count");
  EXPECT_EQ(j["scalars"][1]["max"], 6.0);
}

TEST(ViewerRequests, CameraMaskComesFromItsFileOrIsComputedForThatCamera) {
  test::TempDir dir;
  const test::SphereWall s = test::sphere_in_front_of_wall();
  std::vector<std::uint8_t> file_mask(s.cloud.size());
  for (std::size_t i = 0; i < file_mask.size(); ++i) file_mask[i] = i % 5 == 1;
  write_mask_file(dir.file("view_0000.mask"), file_mask);
  std::vector<ViewerCamera> cameras{{"from file", s.camera, dir.file("view_0000.mask")}, {"computed", s.camera, {}}};
  const ViewerScene scene = scene_of(s.cloud, cameras);
  ViewerWorkspace ws;
  const std::vector<std::uint8_t> a = bits_of(get(scene, ws, "/api/cameras/0/mask"), s.cloud.size());
  for (std::size_t j = 0; j < a.size(); ++j) ASSERT_EQ(a[j], file_mask[scene.order[j]]);
  const ViewerResponse computed = get(scene, ws, "/api/cameras/1/mask");
  const ViewerResponse live = handle_viewer_request(scene, ws, {"POST", "/api/visibility", camera_to_json(s.camera)});
  EXPECT_EQ(computed.body, live.body);
  EXPECT_TRUE(computed.headers.count("X-Pointvis-Ms"));
}

TEST(ViewerScene, CameraFilesInWorldCoordinatesMeetAGeoreferencedCloud) {
  // The scene of the test above, georeferenced: positions relative to a UTM-like origin, the camera
  // (as every camera file) in world coordinates.
  test::SphereWall s = test::sphere_in_front_of_wall();
  const Vec3d origin{512000.25, 5400000.5, 310};
  s.cloud.origin = origin;
  const Camera world = test::look_at(Vec3d{0, 0, 3} + origin, origin, 320, 240, 50);
  const ViewerScene scene = scene_of(s.cloud, {{"world", world, {}}});
  EXPECT_EQ(scene.origin, origin);
  // The scene's camera is in the positions' frame: the page orbits and asks with it.
  const Vec3d eye = eye_position(scene.cameras[0].camera);
  EXPECT_NEAR(eye.x, 0, 1e-6);
  EXPECT_NEAR(eye.y, 0, 1e-6);
  EXPECT_NEAR(eye.z, 3, 1e-6);
  ViewerWorkspace ws;
  const ViewerResponse from_file = get(scene, ws, "/api/cameras/0/mask");
  ASSERT_EQ(from_file.status, 200) << from_file.body;
  const ViewerResponse live = handle_viewer_request(scene, ws, {"POST", "/api/visibility", camera_to_json(s.camera)});
  EXPECT_EQ(from_file.body, live.body) << "the world camera and the same camera in the local frame see the same points";
  std::size_t visible = 0;
  for (std::uint8_t v : bits_of(from_file, s.cloud.size())) visible += v;
  EXPECT_GT(visible, s.cloud.size() / 4) << "a camera left in world coordinates would see nothing";
  // The page learns the origin, to show world coordinates and export world cameras.
  const nlohmann::json j = nlohmann::json::parse(get(scene, ws, "/api/scene").body);
  EXPECT_DOUBLE_EQ(j["origin"][0].get<double>(), origin.x);
  EXPECT_DOUBLE_EQ(j["origin"][1].get<double>(), origin.y);
}

TEST(ViewerRequests, ThePageIsServedFromTheCompiledInAssets) {
  const ViewerScene scene = scene_of(test::grid_plane(0, 1, 0, 1, 0, 10, 10));
  ViewerWorkspace ws;
  const ViewerResponse index = get(scene, ws, "/");
  EXPECT_EQ(index.status, 200);
  EXPECT_NE(index.body.find("viewer.js"), std::string::npos);
  EXPECT_EQ(index.content_type.rfind("text/html", 0), 0u);
  EXPECT_EQ(get(scene, ws, "/viewer.js").content_type.rfind("text/javascript", 0), 0u);
  EXPECT_EQ(get(scene, ws, "/viewer.css").status, 200);
  EXPECT_EQ(get(scene, ws, "/index.html").body, index.body);
}

TEST(ViewerRequests, MalformedRequestsGetA4xxNamingWhatWasExpected) {
  const test::SphereWall s = test::sphere_in_front_of_wall();
  std::vector<ViewerCamera> cameras{{"c", s.camera, {}}};
  const ViewerScene scene = scene_of(s.cloud, cameras);
  ViewerWorkspace ws;
  const std::size_t chunks = scene.chunk_begin.size() - 1;
  for (const std::string& path :
       {"/api/points/" + std::to_string(chunks) + "/positions", std::string("/api/points/-1/positions"),
        std::string("/api/points/01/positions"), std::string("/api/points/1x/positions"), std::string("/api/points//positions"),
        std::string("/api/points/0/heights"), std::string("/api/points/0"), std::string("/api/points/0/positions/x"),
        std::string("/api/points/99999999999999999999/positions"), std::string("/api/scalars/0"),
        std::string("/api/cameras/1/mask"), std::string("/api/cameras/0"), std::string("/api/mask"),
        std::string("/api/nothing"), std::string("/../../etc/passwd"), std::string("/api/../viewer.js"),
        std::string("/%2e%2e/etc/passwd"), std::string("/data/dragon_res2.ply"), std::string("")}) {
    const ViewerResponse r = get(scene, ws, path);
    EXPECT_EQ(r.status, 404) << path;
    EXPECT_FALSE(r.body.empty()) << path;
  }
  EXPECT_EQ(handle_viewer_request(scene, ws, {"PUT", "/api/scene", {}}).status, 405);
  EXPECT_EQ(handle_viewer_request(scene, ws, {"GET", "/api/visibility", {}}).status, 405);
  EXPECT_EQ(handle_viewer_request(scene, ws, {"POST", "/api/scene", {}}).status, 405);
  EXPECT_EQ(handle_viewer_request(scene, ws, {"POST", "/api/visibility", std::string(kMaxViewerRequestBytes + 1, ' ')}).status,
            413);

  std::string big = camera_to_json(s.camera);
  big.replace(big.find("\"width\":320"), 11, "\"width\":4097");
  for (const std::string& body :
       {std::string(), std::string("not json"), std::string("{\"width\":320"), std::string("[]"), std::string("{}"),
        std::string("{\"width\":320,\"height\":240}"), big,
        std::string("{\"width\":0,\"height\":240,\"eye\":[0,0,3],\"target\":[0,0,0]}"),
        std::string("{\"width\":320,\"height\":240,\"eye\":[0,0,0],\"target\":[0,0,0]}"),
        std::string("{\"width\":320,\"height\":240,\"fx\":-1,\"fy\":1,\"cx\":0,\"cy\":0,\"world_to_camera\":[1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1]}"),
        std::string("{\"width\":320,\"height\":240,\"fx\":1,\"fy\":1,\"cx\":0,\"cy\":0,\"world_to_camera\":[2,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1]}"),
        std::string("{\"width\":1e400,\"height\":240,\"eye\":[0,0,3],\"target\":[0,0,0]}"),
        std::string("{\"width\":\"320\",\"height\":240,\"eye\":[0,0,3],\"target\":[0,0,0]}"),
        std::string(20000, '[')}) {
    const ViewerResponse r = handle_viewer_request(scene, ws, {"POST", "/api/visibility", body});
    EXPECT_EQ(r.status, 400) << body.substr(0, 80) << " -> " << r.body;
    EXPECT_NE(r.body.find("request body"), std::string::npos) << r.body;
  }
  // The server still answers after all that.
  EXPECT_EQ(handle_viewer_request(scene, ws, {"POST", "/api/visibility", camera_to_json(s.camera)}).status, 200);
}

TEST(ViewerScene, BitMasksRoundTripAndRefuseTheWrongLength) {
  std::vector<std::uint8_t> mask{1, 0, 1, 1, 0, 0, 0, 1, 1, 0, 1};
  const std::string bits = pack_mask_bits(mask);
  ASSERT_EQ(bits.size(), 2u);
  EXPECT_EQ(static_cast<unsigned char>(bits[0]), 0b10001101u);
  EXPECT_EQ(static_cast<unsigned char>(bits[1]), 0b101u);
  EXPECT_EQ(unpack_mask_bits(std::as_bytes(std::span(bits.data(), bits.size())), mask.size(), "m"), mask);
  EXPECT_THROW(unpack_mask_bits(std::as_bytes(std::span(bits.data(), 1)), mask.size(), "m"), Error);
}

}  // namespace
}  // namespace pointvis
