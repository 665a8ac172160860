// The pointvis binary end to end: files it writes, counts it reports, exit codes and messages.
// Each test runs the real executable (test::cli_path()) in a fresh TempDir.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "pointvis/pointvis.h"
#include "test_support.h"

namespace pointvis {
namespace {

using test::pointvis_cli;
using test::shell_quote;

namespace fs = std::filesystem;
using nlohmann::json;

/// A camera framing `model` (as the CLI's default view would, but from +z), as a JSON file.
std::string write_framing_camera(const test::TempDir& dir, const std::string& model, int side) {
  PointCloud cloud = read_point_cloud(model);
  Bounds box = bounding_box(cloud.positions);
  std::string path = dir.file("camera.json");
  test::write_text(path, camera_to_json(frame_bounds(box.min, box.max, side, side)));
  return path;
}

std::vector<std::uint8_t> read_mask(const std::string& path) {
  std::string text = test::read_text(path);
  std::vector<std::uint8_t> mask;
  std::size_t start = 0;
  while (start < text.size()) {
    auto end = text.find('\n', start);
    EXPECT_NE(end, std::string::npos) << "mask line without a newline";
    if (end == std::string::npos) break;
    std::string line = text.substr(start, end - start);
    EXPECT_TRUE(line == "0" || line == "1") << "mask line '" << line << "'";
    mask.push_back(line == "1" ? 1 : 0);
    start = end + 1;
  }
  return mask;
}

std::size_t count_ones(const std::vector<std::uint8_t>& mask) {
  return static_cast<std::size_t>(std::count(mask.begin(), mask.end(), std::uint8_t{1}));
}

/// points_in splits exactly into the stages' removals and the visible points (pixel mode).
void expect_counts_add_up(const json& s) {
  EXPECT_EQ(s.at("points_in").get<std::size_t>(),
            s.at("outside_view").get<std::size_t>() + s.at("back_points").get<std::size_t>() +
                s.at("depth_hidden").get<std::size_t>() + s.at("window_hidden").get<std::size_t>() +
                s.at("visible").get<std::size_t>());
}

// ---- render -----------------------------------------------------------------------------------

TEST(CliRender, DragonFillsPartOfTheFramedView) {
  test::TempDir dir;
  std::string png = dir.file("dragon.png");
  std::string out;
  ASSERT_EQ(pointvis_cli("render " + shell_quote(test::data_path("dragon_res2.ply")) + " -o " + shell_quote(png) +
                             " --size 512x512 --background 0,0,0 --quiet",
                         &out),
            0)
      << out;
  Image image = read_image(png);
  ASSERT_EQ(image.width, 512);
  ASSERT_EQ(image.height, 512);
  // The default view puts the bounding sphere's tangent cone exactly on the vertical field of
  // view, so the sphere (and every point inside it) projects into the inscribed circle of the
  // square image: no drawn pixel lies outside it (one pixel of slack for rounding). That circle is
  // pi/4 = 78.5 % of the image and the dragon fills well under that of its own bounding sphere, so
  // < 60 %; it is also no speck: its longest extent is at least 1/sqrt(3) of the sphere's diameter
  // and, drawn with gaps filled, it covers more than 5 % of the image.
  std::size_t drawn = 0, outside_circle = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      if (image.at(x, y) == Rgb8{0, 0, 0}) continue;
      ++drawn;
      double dx = x + 0.5 - 256, dy = y + 0.5 - 256;
      if (std::sqrt(dx * dx + dy * dy) > 256 + 1) ++outside_circle;
    }
  double total = 512.0 * 512.0;
  EXPECT_GT(static_cast<double>(drawn), 0.05 * total);
  EXPECT_LT(static_cast<double>(drawn), 0.60 * total);
  EXPECT_EQ(outside_circle, 0u);
}

TEST(CliRender, StatsJsonCountsAddUpAndHoldTheCamera) {
  test::TempDir dir;
  std::string spot = test::data_path("spot.ply");
  std::string out;
  ASSERT_EQ(pointvis_cli("render " + shell_quote(spot) + " -o " + shell_quote(dir.file("spot.png")) + " --size 256x192 --stats " +
                             shell_quote(dir.file("stats.json")),
                         &out),
            0)
      << out;
  json j = json::parse(test::read_text(dir.file("stats.json")));
  std::size_t n = read_point_cloud(spot).size();
  EXPECT_EQ(j.at("points").get<std::size_t>(), n);
  EXPECT_EQ(j.at("input").get<std::string>(), spot);
  EXPECT_EQ(j.at("image").at("width").get<int>(), 256);
  EXPECT_EQ(j.at("image").at("height").get<int>(), 192);
  const json& s = j.at("stats");
  EXPECT_EQ(s.at("points_in").get<std::size_t>(), n);
  expect_counts_add_up(s);
  for (const char* key : {"filled", "surface_added", "ms_back_points", "ms_depth", "ms_window", "ms_fill",
                          "ms_surface", "ms_total"})
    EXPECT_TRUE(s.contains(key)) << key;
  // The whole model is framed, and a closed model seen from outside shows some points and hides others.
  EXPECT_EQ(s.at("outside_view").get<std::size_t>(), 0u);
  EXPECT_GT(s.at("visible").get<std::size_t>(), 0u);
  EXPECT_GT(s.at("back_points").get<std::size_t>(), 0u);
  // The camera round-trips through the library's own JSON reader.
  Camera camera = camera_from_json(j.at("camera").dump());
  EXPECT_EQ(camera.width, 256);
  EXPECT_EQ(camera.height, 192);
  EXPECT_TRUE(j.at("warnings").is_array());
}

TEST(CliRender, EyeWithoutTargetAimsAtTheBoundingBoxCentre) {
  test::TempDir dir;
  std::string spot = test::data_path("spot.ply");
  std::string out;
  ASSERT_EQ(pointvis_cli("render " + shell_quote(spot) + " -o " + shell_quote(dir.file("x.png")) +
                             " --eye 2,1,3 --size 64x48 --fov 30 -q --stats " + shell_quote(dir.file("s.json")),
                         &out),
            0)
      << out;
  Camera camera = camera_from_json(json::parse(test::read_text(dir.file("s.json"))).at("camera").dump());
  Bounds box = bounding_box(read_point_cloud(spot).positions);
  // The target lies on the optical axis, which meets the image at its centre.
  ImagePoint centre = project(camera, (to_double(box.min) + to_double(box.max)) * 0.5);
  EXPECT_NEAR(centre.u, 32, 1e-6);
  EXPECT_NEAR(centre.v, 24, 1e-6);
  Vec3d eye = eye_position(camera);
  EXPECT_NEAR(eye.x, 2, 1e-6);
  EXPECT_NEAR(eye.y, 1, 1e-6);
  EXPECT_NEAR(eye.z, 3, 1e-6);
  // fov 30 degrees: fy = (height / 2) / tan(15 degrees).
  EXPECT_NEAR(camera.fy, 24 / std::tan(15 * std::acos(-1.0) / 180), 1e-6);
}

TEST(CliRender, WithoutDepthStageNothingIsDepthOrWindowHidden) {
  test::TempDir dir;
  std::string out;
  ASSERT_EQ(pointvis_cli("render " + shell_quote(test::data_path("spot.ply")) + " -o " + shell_quote(dir.file("f1.png")) +
                             " --size 128x128 --stages cull --quiet --stats " + shell_quote(dir.file("s.json")),
                         &out),
            0)
      << out;
  const json s = json::parse(test::read_text(dir.file("s.json"))).at("stats");
  EXPECT_EQ(s.at("depth_hidden").get<std::size_t>(), 0u);
  EXPECT_EQ(s.at("window_hidden").get<std::size_t>(), 0u);
  expect_counts_add_up(s);
}

TEST(CliRender, WindowStageWithoutDepthIsAUsageError) {
  test::TempDir dir;
  std::string out;
  EXPECT_EQ(pointvis_cli("render " + shell_quote(test::data_path("spot.ply")) + " -o " + shell_quote(dir.file("x.png")) +
                             " --stages cull,window",
                         &out),
            2)
      << out;
  EXPECT_NE(out.find("depth"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir.file("x.png")));
}

TEST(CliRender, CameraFileWithLookAtOptionsIsAUsageError) {
  test::TempDir dir;
  std::string camera = write_framing_camera(dir, test::data_path("spot.ply"), 64);
  std::string out;
  EXPECT_EQ(pointvis_cli("render " + shell_quote(test::data_path("spot.ply")) + " -o " + shell_quote(dir.file("x.png")) +
                             " --camera " + shell_quote(camera) + " --eye 0,0,5",
                         &out),
            2)
      << out;
  EXPECT_NE(out.find("--eye"), std::string::npos) << out;
}

TEST(CliRender, CameraFileSetsTheImageSize) {
  test::TempDir dir;
  std::string camera = write_framing_camera(dir, test::data_path("spot.ply"), 96);
  std::string out;
  ASSERT_EQ(pointvis_cli("render " + shell_quote(test::data_path("spot.ply")) + " -o " + shell_quote(dir.file("x.png")) +
                             " --camera " + shell_quote(camera) + " --gaps mark --splat 2 --splat-shape disk --quiet",
                         &out),
            0)
      << out;
  Image image = read_image(dir.file("x.png"));
  EXPECT_EQ(image.width, 96);
  EXPECT_EQ(image.height, 96);
}

TEST(CliRender, JpegByExtensionAndOtherExtensionsRefused) {
  test::TempDir dir;
  const std::string spot = shell_quote(test::data_path("spot.ply"));
  std::string out;
  ASSERT_EQ(pointvis_cli("render " + spot + " -o " + shell_quote(dir.file("spot.JPG")) + " --size 96x64 -q", &out), 0) << out;
  const std::string bytes = test::read_text(dir.file("spot.JPG"));
  ASSERT_GE(bytes.size(), 3u);
  EXPECT_EQ(static_cast<unsigned char>(bytes[0]), 0xFF);  // JPEG's start-of-image marker, not PNG's
  EXPECT_EQ(static_cast<unsigned char>(bytes[1]), 0xD8);
  const Image image = read_image(dir.file("spot.JPG"));
  EXPECT_EQ(image.width, 96);
  EXPECT_EQ(image.height, 64);
  // An extension it cannot write is refused before any work, and nothing is written.
  EXPECT_EQ(pointvis_cli("render " + spot + " -o " + shell_quote(dir.file("spot.bmp")) + " -q", &out), 2) << out;
  EXPECT_NE(out.find(".png, .jpg or .jpeg"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir.file("spot.bmp")));
}

TEST(CliRender, CameraListGivesOneImagePerViewSameAsSingleRuns) {
  test::TempDir dir;
  const std::string spot = test::data_path("spot.ply");
  const Bounds box = bounding_box(read_point_cloud(spot).positions);
  std::vector<Camera> cams;
  for (const Vec3d from : {Vec3d{0, 0, 1}, Vec3d{1, 0.3, 0}}) cams.push_back(frame_bounds(box.min, box.max, 80, 60, 40, from));
  test::write_text(dir.file("cams.json"), test::camera_list_json(cams));
  std::string out;
  ASSERT_EQ(pointvis_cli("render " + shell_quote(spot) + " --cameras " + shell_quote(dir.file("cams.json")) + " --out-dir " +
                             shell_quote(dir.file("out")) + " -q",
                         &out),
            0)
      << out;
  const json views = json::parse(test::read_text(dir.file("out/views.json")));
  EXPECT_TRUE(views.at("complete").get<bool>());
  ASSERT_EQ(views.at("views").size(), 2u);
  for (std::size_t k = 0; k < cams.size(); ++k) {
    test::write_text(dir.file("one.json"), camera_to_json(cams[k]));
    ASSERT_EQ(pointvis_cli("render " + shell_quote(spot) + " --camera " + shell_quote(dir.file("one.json")) + " -o " +
                               shell_quote(dir.file("one.png")) + " -q",
                           &out),
              0)
        << out;
    const std::string file = views.at("views").at(k).at("file").get<std::string>();
    EXPECT_EQ(read_image(dir.file("out/" + file)).rgb, read_image(dir.file("one.png")).rgb) << file;
  }
  EXPECT_EQ(pointvis_cli("render " + shell_quote(spot) + " --cameras " + shell_quote(dir.file("cams.json")) + " -q", &out), 2);
  EXPECT_NE(out.find("--out-dir"), std::string::npos) << out;
}

// The images are written on a thread of their own (FileWriteQueue): one that cannot be written is
// a failed view, named, with exit code 4, and each view is done exactly where its image is there.
TEST(CliRender, AnImageThatCannotBeWrittenIsAFailedView) {
  test::TempDir dir;
  const std::string spot = test::data_path("spot.ply");
  const Bounds box = bounding_box(read_point_cloud(spot).positions);
  std::vector<Camera> cams;
  for (const Vec3d from : {Vec3d{0, 0, 1}, Vec3d{1, 0.3, 0}, Vec3d{0, 1, 0.2}})
    cams.push_back(frame_bounds(box.min, box.max, 80, 60, 40, from));
  test::write_text(dir.file("cams.json"), test::camera_list_json(cams));
  fs::create_directories(dir.file("out/view_0001.png"));  // a folder where view 1's image goes
  std::string out;
  EXPECT_EQ(pointvis_cli("render " + shell_quote(spot) + " --cameras " + shell_quote(dir.file("cams.json")) + " --out-dir " +
                             shell_quote(dir.file("out")) + " --threads 1 -q",
                         &out),
            4)
      << out;
  EXPECT_NE(out.find("view_0001.png"), std::string::npos) << out;
  const json views = json::parse(test::read_text(dir.file("out/views.json")));
  EXPECT_FALSE(views.at("complete").get<bool>());
  EXPECT_EQ(views.at("views").at(1).at("status"), "failed");
  std::size_t done = 0;
  for (int k = 0; k < 3; ++k) {
    const bool is_done = !views.at("views").at(k).contains("status");
    EXPECT_EQ(is_done, k != 1 && fs::is_regular_file(dir.file("out/view_000" + std::to_string(k) + ".png"))) << k;
    done += is_done;
  }
  EXPECT_TRUE(fs::is_regular_file(dir.file("out/view_0000.png")));
  EXPECT_EQ(views.at("views_written").get<std::size_t>(), done);
  EXPECT_NE(out.find(std::to_string(done) + " of 3 views drawn"), std::string::npos) << out;
}

// ---- visible ----------------------------------------------------------------------------------

struct VisibleRun {
  std::vector<std::uint8_t> mask;
  json stats;
};

VisibleRun run_visible(const test::TempDir& dir, const std::string& camera, const std::string& mode) {
  std::string mask = dir.file("mask_" + mode + ".txt");
  std::string stats = dir.file("stats_" + mode + ".json");
  std::string out;
  int rc = pointvis_cli("visible " + shell_quote(test::data_path("spot.ply")) + " --camera " + shell_quote(camera) + " --mode " +
                            mode + " --mask " + shell_quote(mask) + " --stats " + shell_quote(stats),
                        &out);
  EXPECT_EQ(rc, 0) << out;
  if (rc != 0) return {};
  return {read_mask(mask), json::parse(test::read_text(stats)).at("stats")};
}

TEST(CliVisible, MaskHasOneLinePerPointAndMatchesStatsInBothModes) {
  test::TempDir dir;
  std::string camera = write_framing_camera(dir, test::data_path("spot.ply"), 256);
  std::size_t n = read_point_cloud(test::data_path("spot.ply")).size();
  VisibleRun pixel = run_visible(dir, camera, "pixel");
  VisibleRun surface = run_visible(dir, camera, "surface");
  ASSERT_EQ(pixel.mask.size(), n);
  ASSERT_EQ(surface.mask.size(), n);
  EXPECT_EQ(count_ones(pixel.mask), pixel.stats.at("visible").get<std::size_t>());
  EXPECT_EQ(count_ones(surface.mask), surface.stats.at("visible").get<std::size_t>());
  expect_counts_add_up(pixel.stats);
  EXPECT_GT(count_ones(pixel.mask), 0u);
  EXPECT_LT(count_ones(surface.mask), n);  // a closed model never shows all of itself
  // Surface mode adds the points just behind the pixel winners (and drops the few winners that
  // lie behind the splatted front surface), so it sees more points.
  EXPECT_GE(count_ones(surface.mask), count_ones(pixel.mask));
}

// A cloud without normals (XYZ text of a sphere): by default its normals are estimated, so back
// points are removed; --no-estimate-normals skips stage 1 with a warning instead.
TEST(CliVisible, CloudWithoutNormalsGetsEstimatedNormalsUnlessTurnedOff) {
  test::TempDir dir;
  PointCloud sphere = test::random_sphere({0, 0, 0}, 1, 4000, 21);
  sphere.normals.clear();
  const std::string cloud = dir.file("sphere.xyz");
  write_xyz(cloud, sphere);
  const std::string camera = dir.file("camera.json");
  test::write_text(camera, camera_to_json(test::look_at({0, 0, 4}, {0, 0, 0}, 128, 128)));
  std::string out;
  ASSERT_EQ(pointvis_cli("visible " + shell_quote(cloud) + " --camera " + shell_quote(camera) + " --mode pixel --stats " +
                             shell_quote(dir.file("est.json")),
                         &out),
            0)
      << out;
  EXPECT_NE(out.find("estimated"), std::string::npos) << out;
  const json est = json::parse(test::read_text(dir.file("est.json")));
  // About half the sphere faces away from an eye 4 radii away (z < 1/4 of the radius).
  EXPECT_GT(est.at("stats").at("back_points").get<std::size_t>(), sphere.size() / 3);
  ASSERT_EQ(pointvis_cli("visible " + shell_quote(cloud) + " --camera " + shell_quote(camera) +
                             " --mode pixel --no-estimate-normals --stats " + shell_quote(dir.file("raw.json")),
                         &out),
            0)
      << out;
  // What the user asked for is not warned about (issue 9), nor is it a note about estimating.
  EXPECT_EQ(out.find("warning"), std::string::npos) << out;
  EXPECT_EQ(out.find("estimated"), std::string::npos) << out;
  const json raw = json::parse(test::read_text(dir.file("raw.json")));
  EXPECT_EQ(raw.at("stats").at("back_points").get<std::size_t>(), 0u);
}

TEST(CliVisible, PlyOutputCarriesTheMask) {
  test::TempDir dir;
  std::string spot = test::data_path("spot.ply");
  std::string camera = write_framing_camera(dir, spot, 128);
  std::string ply = dir.file("visible.ply");
  std::string mask_path = dir.file("mask.txt");
  std::string out;
  ASSERT_EQ(pointvis_cli("visible " + shell_quote(spot) + " --camera " + shell_quote(camera) + " -o " + shell_quote(ply) + " --mask " +
                             shell_quote(mask_path),
                         &out),
            0)
      << out;
  EXPECT_NE(out.find("visible"), std::string::npos) << "summary line: " << out;
  PlyData data = read_ply(ply);
  std::vector<std::uint8_t> mask = read_mask(mask_path);
  ASSERT_EQ(data.points.size(), read_point_cloud(spot).size());
  ASSERT_EQ(mask.size(), data.points.size());
  auto attribute = std::find_if(data.points.extra.begin(), data.points.extra.end(),
                                [](const ScalarAttribute& a) { return a.name == "visible"; });
  ASSERT_NE(attribute, data.points.extra.end());
  EXPECT_EQ(attribute->type, ScalarType::uint8);
  ASSERT_EQ(attribute->values.size(), mask.size());
  for (std::size_t i = 0; i < mask.size(); ++i) ASSERT_EQ(attribute->values[i], static_cast<double>(mask[i])) << "point " << i;

  // Run again on its own output: the old `visible` is replaced, not duplicated.
  std::string again = dir.file("again.ply");
  ASSERT_EQ(pointvis_cli("visible " + shell_quote(ply) + " --camera " + shell_quote(camera) + " -o " + shell_quote(again) + " -q", &out),
            0)
      << out;
  PlyData data2 = read_ply(again);
  EXPECT_EQ(std::count_if(data2.points.extra.begin(), data2.points.extra.end(),
                          [](const ScalarAttribute& a) { return a.name == "visible"; }),
            1);
}

TEST(CliVisible, NeedsAnOutputAndACamera) {
  test::TempDir dir;
  std::string spot = test::data_path("spot.ply");
  std::string camera = write_framing_camera(dir, spot, 64);
  std::string out;
  EXPECT_EQ(pointvis_cli("visible " + shell_quote(spot) + " --camera " + shell_quote(camera), &out), 2) << out;
  EXPECT_EQ(pointvis_cli("visible " + shell_quote(spot) + " --mask " + shell_quote(dir.file("m.txt")), &out), 2) << out;
  EXPECT_NE(out.find("camera"), std::string::npos) << out;
  EXPECT_EQ(pointvis_cli("visible " + shell_quote(spot) + " --camera " + shell_quote(camera) + " --mode pixel --tolerance 0.1 "
                         "--mask " + shell_quote(dir.file("m.txt")), &out), 2) << out;
  EXPECT_FALSE(fs::exists(dir.file("m.txt")));
}

// ---- sample -----------------------------------------------------------------------------------

TEST(CliSample, VerticesOfSpotAreItsVertexElement) {
  test::TempDir dir;
  std::string out;
  ASSERT_EQ(pointvis_cli("sample " + shell_quote(test::data_path("spot.ply")) + " --vertices -o " +
                             shell_quote(dir.file("v.ply")),
                         &out),
            0)
      << out;
  // spot.ply's header declares 3225 vertices, every one used by a face (data/README.md).
  PointCloud points = read_point_cloud(dir.file("v.ply"));
  EXPECT_EQ(points.size(), 3225u);
  EXPECT_EQ(points.size(), read_mesh(test::data_path("spot.ply")).positions.size());
  EXPECT_TRUE(points.has_normals());
}

TEST(CliSample, SameSeedGivesTheSameFileAndAnotherSeedDoesNot) {
  test::TempDir dir;
  std::string spot = shell_quote(test::data_path("spot.ply"));
  std::string out;
  for (const char* name : {"a.ply", "b.ply"})
    ASSERT_EQ(pointvis_cli("sample " + spot + " -n 5000 --seed 3 -o " + shell_quote(dir.file(name)), &out), 0) << out;
  ASSERT_EQ(pointvis_cli("sample " + spot + " -n 5000 --seed 4 -o " + shell_quote(dir.file("c.ply")), &out), 0) << out;
  std::string a = test::read_text(dir.file("a.ply"));
  EXPECT_EQ(a, test::read_text(dir.file("b.ply")));
  EXPECT_NE(a, test::read_text(dir.file("c.ply")));
  EXPECT_EQ(read_point_cloud(dir.file("a.ply")).size(), 5000u);
}

TEST(CliSample, NeedsExactlyOneOfVerticesAndCount) {
  test::TempDir dir;
  std::string spot = shell_quote(test::data_path("spot.ply"));
  std::string out;
  EXPECT_EQ(pointvis_cli("sample " + spot + " -o " + shell_quote(dir.file("x.ply")), &out), 2) << out;
  EXPECT_EQ(pointvis_cli("sample " + spot + " --vertices -n 10 -o " + shell_quote(dir.file("x.ply")), &out), 2) << out;
  EXPECT_EQ(pointvis_cli("sample " + spot + " --vertices --seed 2 -o " + shell_quote(dir.file("x.ply")), &out), 2) << out;
  EXPECT_EQ(pointvis_cli("sample " + spot + " -n 0 -o " + shell_quote(dir.file("x.ply")), &out), 2) << out;
  EXPECT_FALSE(fs::exists(dir.file("x.ply")));
  // More points than memory holds go only to a PLY (streamed as they are made); past 2^32 - 2 (what
  // a streamed `visible` takes) not even there. Refused before any work.
  EXPECT_EQ(pointvis_cli("sample " + spot + " -n 100000001 -o " + shell_quote(dir.file("x.xyz")), &out), 2) << out;
  EXPECT_NE(out.find("write a .ply"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir.file("x.xyz")));
  EXPECT_EQ(pointvis_cli("sample " + spot + " -n 4294967295 -o " + shell_quote(dir.file("x.ply")), &out), 2) << out;
  EXPECT_FALSE(fs::exists(dir.file("x.ply")));
}

// ---- figures ----------------------------------------------------------------------------------

TEST(CliFigures, SpotGivesFiveFiguresAndAnIndexThatShowsThem) {
  test::TempDir dir;
  std::string figures = dir.file("figs");
  std::string out;
  ASSERT_EQ(pointvis_cli("figures " + shell_quote(test::data_path("spot.ply")) + " -o " + shell_quote(figures) +
                             " --size 192x160 --quiet",
                         &out),
            0)
      << out;
  std::string html = test::read_text(figures + "/index.html");
  for (int number : {1, 4, 6, 7, 8}) {
    std::string name = "spot_fig" + std::to_string(number) + ".png";
    Image image = read_image(figures + "/" + name);
    EXPECT_EQ(image.width, 192) << name;
    EXPECT_EQ(image.height, 160) << name;
    EXPECT_NE(html.find("src=\"" + name + "\""), std::string::npos) << name;
    EXPECT_NE(html.find("Figure " + std::to_string(number)), std::string::npos) << number;
  }
  json stats = json::parse(test::read_text(figures + "/stats.json"));
  ASSERT_EQ(stats.at("models").size(), 1u);
  const json& figs = stats.at("models").at(0).at("figures");
  ASSERT_EQ(figs.size(), 5u);
  for (const json& f : figs) expect_counts_add_up(f.at("stats"));
  // Figure 1 runs stage 1 only; Figure 8 runs all three and fills (at most) the pixels stage 3 hid.
  EXPECT_EQ(figs.at(0).at("stats").at("depth_hidden").get<std::size_t>(), 0u);
  EXPECT_EQ(figs.at(0).at("stats").at("filled").get<std::size_t>(), 0u);
  EXPECT_GT(figs.at(4).at("stats").at("depth_hidden").get<std::size_t>(), 0u);
  EXPECT_LE(figs.at(4).at("stats").at("filled").get<std::size_t>(),
            figs.at(4).at("stats").at("window_hidden").get<std::size_t>());
  // Figures 6, 7 and 8 differ only in how they draw the window-hidden points, not in which they are.
  for (std::size_t i : {2u, 3u})
    EXPECT_EQ(figs.at(i).at("stats").at("visible"), figs.at(4).at("stats").at("visible")) << i;
}

// ---- errors and exit codes --------------------------------------------------------------------

/// One readable line, no stack trace or CLI11 banner.
void expect_one_error_line(const std::string& out) {
  auto first = out.find("pointvis: error: ");
  EXPECT_NE(first, std::string::npos) << out;
  EXPECT_EQ(out.find("pointvis: error: ", first + 1), std::string::npos) << out;
  EXPECT_EQ(out.find("terminate called"), std::string::npos) << out;
}

TEST(CliErrors, UnknownOptionIsAUsageError) {
  test::TempDir dir;
  std::string out;
  EXPECT_EQ(pointvis_cli("render " + shell_quote(test::data_path("spot.ply")) + " -o " + shell_quote(dir.file("x.png")) +
                             " --no-such-option",
                         &out),
            2);
  expect_one_error_line(out);
  EXPECT_EQ(pointvis_cli("", &out), 2) << out;  // no subcommand
  EXPECT_EQ(pointvis_cli("render", &out), 2) << out;  // no INPUT, no -o
}

TEST(CliErrors, BadOptionValuesAreUsageErrors) {
  test::TempDir dir;
  std::string base = "render " + shell_quote(test::data_path("spot.ply")) + " -o " + shell_quote(dir.file("x.png")) + " ";
  std::string out;
  for (const char* bad : {"--k -1", "--k 0", "--size 12x", "--size 0x10", "--eye 1,2", "--gaps sometimes",
                          "--background 1,2,300", "--splat 65", "--stages cull,depht", "--target 0,0,0"}) {
    EXPECT_EQ(pointvis_cli(base + bad, &out), 2) << bad << "\n" << out;
    expect_one_error_line(out);
  }
  EXPECT_FALSE(fs::exists(dir.file("x.png")));
}

// Issue 10, item 12: `--k 0` printed the smallest double in 300 digits, `--fov 0` said the eye was NaN.
TEST(CliErrors, ZeroKAndZeroFovSayWhatWasWrongReadably) {
  test::TempDir dir;
  const std::string base = "visible " + shell_quote(test::data_path("spot.ply")) + " --eye 1,1,1 --mask " +
                           shell_quote(dir.file("m.txt")) + " ";
  std::string out;
  EXPECT_EQ(pointvis_cli(base + "--k 0", &out), 2) << out;
  EXPECT_NE(out.find("got '0'"), std::string::npos) << out;
  EXPECT_LT(out.size(), 200u) << out;
  EXPECT_EQ(pointvis_cli(base + "--fov 0", &out), 2) << out;
  EXPECT_NE(out.find("(0, 180)"), std::string::npos) << out;
  EXPECT_EQ(out.find("nan"), std::string::npos) << out;
  EXPECT_EQ(out.find("NaN"), std::string::npos) << out;
  expect_one_error_line(out);
}

TEST(CliErrors, MissingInputIsAnInputErrorNamingThePath) {
  test::TempDir dir;
  std::string missing = dir.file("no_such_cloud.ply");
  std::string out;
  EXPECT_EQ(pointvis_cli("render " + shell_quote(missing) + " -o " + shell_quote(dir.file("x.png")), &out), 3) << out;
  expect_one_error_line(out);
  EXPECT_NE(out.find(missing), std::string::npos) << out;
}

TEST(CliErrors, MalformedCameraJsonIsAnInputErrorNamingTheKey) {
  test::TempDir dir;
  std::string camera = dir.file("bad_camera.json");
  test::write_text(camera, R"({"width": 64, "height": 64, "eye": [0, 0, 3], "target": "origin"})");
  std::string out;
  EXPECT_EQ(pointvis_cli("visible " + shell_quote(test::data_path("spot.ply")) + " --camera " + shell_quote(camera) +
                             " --mask " + shell_quote(dir.file("m.txt")),
                         &out),
            3)
      << out;
  expect_one_error_line(out);
  EXPECT_NE(out.find("\"target\""), std::string::npos) << out;
  EXPECT_NE(out.find(camera), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir.file("m.txt")));
}

TEST(CliErrors, OutputWhereNoFolderCanBeMadeIsAnOutputErrorAndLeavesNothing) {
  // Missing folders are created (as mkdir -p); one whose place a file takes cannot be.
  test::TempDir dir;
  test::write_text(dir.file("a_file"), "x");
  std::string folder = dir.file("a_file/sub");
  std::string out;
  EXPECT_EQ(pointvis_cli("render " + shell_quote(test::data_path("spot.ply")) + " --size 32x32 -o " +
                             shell_quote(folder + "/x.png"),
                         &out),
            4)
      << out;
  expect_one_error_line(out);
  EXPECT_NE(out.find(folder), std::string::npos) << out;
  EXPECT_EQ(pointvis_cli("sample " + shell_quote(test::data_path("spot.ply")) + " --vertices -o " +
                             shell_quote(folder + "/x.ply"),
                         &out),
            4)
      << out;
  EXPECT_FALSE(fs::exists(folder));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
}

TEST(CliErrors, DegenerateLookAtIsAUsageError) {
  test::TempDir dir;
  std::string out;
  EXPECT_EQ(pointvis_cli("render " + shell_quote(test::data_path("spot.ply")) + " -o " + shell_quote(dir.file("x.png")) +
                             " --eye 1,2,3 --target 1,2,3",
                         &out),
            2)
      << out;
  expect_one_error_line(out);
  EXPECT_EQ(pointvis_cli("render " + shell_quote(test::data_path("spot.ply")) + " -o " + shell_quote(dir.file("x.png")) +
                             " --eye 0,0,3 --target 0,0,0 --up 0,0,1",
                         &out),
            2)
      << out;
  EXPECT_FALSE(fs::exists(dir.file("x.png")));
}

TEST(CliErrors, HelpAndVersionSucceed) {
  std::string out;
  EXPECT_EQ(pointvis_cli("--help", &out), 0) << out;
  EXPECT_NE(out.find("Exit codes"), std::string::npos) << out;
  for (const char* command : {"render", "visible", "sample", "figures"}) {
    EXPECT_EQ(pointvis_cli(std::string(command) + " --help", &out), 0) << out;
    EXPECT_NE(out.find(command), std::string::npos) << out;
  }
  EXPECT_EQ(pointvis_cli("render --help", &out), 0);
  EXPECT_NE(out.find("--gaps"), std::string::npos) << out;
  EXPECT_EQ(pointvis_cli("--version", &out), 0) << out;
  EXPECT_EQ(out.rfind("pointvis ", 0), 0u) << out;
}

}  // namespace
}  // namespace pointvis
