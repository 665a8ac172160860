// `pointvis visible` with one camera runs the fast path (compute_visible_mask, through
// compute_visible_masks); its mask, in the text file and the PLY property, must be the staged
// reference's (compute_visibility) entry by entry, in both modes, with the cloud's normals and with
// normals the command estimates.
#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "pointvis/pipeline.h"
#include "pointvis/pointvis.h"
#include "test_support.h"

namespace pointvis {
namespace {

using test::pointvis_cli;
using test::shell_quote;

std::vector<std::uint8_t> text_mask(const std::string& path) {
  std::vector<std::uint8_t> mask;
  for (char c : test::read_text(path))
    if (c == '0' || c == '1') mask.push_back(c == '1');
  return mask;
}

std::size_t count_differences(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) differ += (a[i] != 0) != (b[i] != 0);
  return differ;
}

TEST(CliVisible, OneViewEqualsTheStagedReferenceInEveryMode) {
  test::TempDir dir;
  const PointCloud spot = read_point_cloud(test::data_path("spot.ply"));
  ASSERT_TRUE(spot.has_normals());
  PointCloud bare = spot;
  bare.normals.clear();
  const std::string with_normals = dir.file("spot.ply"), without_normals = dir.file("bare.ply");
  write_ply(with_normals, spot);
  write_ply(without_normals, bare);

  const Bounds b = bounding_box(spot.positions);
  const Vec3d c = 0.5 * (to_double(b.min) + to_double(b.max));
  const Camera camera = test::look_at(c + Vec3d{1.2, 0.7, 2.4}, c, 200, 150);
  test::write_text(dir.file("cam.json"), camera_to_json(camera));

  for (const std::string& input : {with_normals, without_normals}) {
    const PointCloud cloud = read_point_cloud(input);
    // What the command does for a cloud without normals: estimate them, facing the camera.
    const VisibilityNormals normals = normals_for_visibility(cloud.positions, cloud.normals, true, {&camera, 1});
    const PointsView points{cloud.positions, normals.normals, {}};
    for (VisibilityMode mode : {VisibilityMode::surface, VisibilityMode::pixel}) {
      const std::string mode_name = visibility_mode_name(mode);
      SCOPED_TRACE(input + ", " + mode_name);
      std::string log;
      ASSERT_EQ(pointvis_cli("visible " + shell_quote(input) + " --camera " + shell_quote(dir.file("cam.json")) +
                                 " --mask " + shell_quote(dir.file("m.txt")) + " -o " + shell_quote(dir.file("out.ply")) +
                                 " --mode " + mode_name + " -q",
                             &log),
                0)
          << log;
      VisibilitySettings s;
      s.mode = mode;
      // Estimated normals come with the cloud's local thickness and spacing, which the command's
      // tolerance and splats follow (VisibleMasksSettings::normals_follow_cloud).
      s.point_thickness = normals.thickness;
      s.point_spacings = normals.spacing;
      const VisibilityResult reference = compute_visibility(camera, points, s);
      const std::vector<std::uint8_t> mask = text_mask(dir.file("m.txt"));
      ASSERT_EQ(mask.size(), cloud.size());
      EXPECT_EQ(count_differences(mask, reference.visible), 0u);
      EXPECT_GT(reference.stats.visible, cloud.size() / 10);
      EXPECT_LT(reference.stats.visible, cloud.size());

      const PointCloud written = read_point_cloud(dir.file("out.ply"));
      std::vector<std::uint8_t> property;
      for (const ScalarAttribute& a : written.extra)
        if (a.name == "visible")
          for (double v : a.values) property.push_back(v != 0);
      ASSERT_EQ(property.size(), cloud.size());
      EXPECT_EQ(count_differences(property, reference.visible), 0u);
    }
  }
}

// A cloud with normals whose points lie 4 spacings off their surface (a sphere, the noise along its
// normals) is measured as one without normals, and the command says so; --no-measure-noise takes it
// as given: no note, and the library's mask with VisibleMasksSettings::noise_follows_cloud off.
TEST(CliVisible, ANoisyCloudWithNormalsIsMeasuredUnlessAskedNotTo) {
  test::TempDir dir;
  PointCloud cloud = test::random_sphere({0, 0, 0}, 1, 20000, 3);
  ASSERT_TRUE(cloud.has_normals());
  const double spacing = estimate_point_spacing(cloud.positions);
  std::mt19937_64 random(4);
  std::normal_distribution<double> noise(0, 4 * spacing);
  for (std::size_t i = 0; i < cloud.size(); ++i)
    cloud.positions[i] = to_float(to_double(cloud.positions[i]) + noise(random) * to_double(cloud.normals[i]));
  write_ply(dir.file("noisy.ply"), cloud);
  const Camera camera = test::look_at({0.5, 0.8, 3.2}, {0, 0, 0}, 256, 256);
  test::write_text(dir.file("cam.json"), camera_to_json(camera));
  const std::string run = "visible " + shell_quote(dir.file("noisy.ply")) + " --camera " + shell_quote(dir.file("cam.json"));

  std::string log;
  ASSERT_EQ(pointvis_cli(run + " --mask " + shell_quote(dir.file("measured.txt")), &log), 0) << log;
  EXPECT_NE(log.find("the cloud is noisy"), std::string::npos) << log;
  EXPECT_NE(log.find("--no-measure-noise"), std::string::npos) << log;
  ASSERT_EQ(pointvis_cli(run + " --no-measure-noise --mask " + shell_quote(dir.file("given.txt")) + " --stats " +
                             shell_quote(dir.file("stats.json")),
                         &log),
            0)
      << log;
  EXPECT_EQ(log.find("the cloud is noisy"), std::string::npos) << log;
  EXPECT_NE(test::read_text(dir.file("stats.json")).find("\"measure_noise\": false"), std::string::npos);

  const PointCloud read = read_point_cloud(dir.file("noisy.ply"));
  for (const bool measure : {true, false}) {
    VisibleMasksSettings settings;
    settings.noise_follows_cloud = measure;
    std::vector<std::uint8_t> mask;
    const VisibleMasksResult r = compute_visible_masks(view(read), {&camera, 1}, settings, [&](const VisibleView& v) {
      mask.assign(v.visible.begin(), v.visible.end());
    });
    EXPECT_EQ(r.noise_measured, measure);
    const std::vector<std::uint8_t> cli = text_mask(dir.file(measure ? "measured.txt" : "given.txt"));
    ASSERT_EQ(cli.size(), read.size());
    EXPECT_EQ(count_differences(cli, mask), 0u) << (measure ? "measured" : "given");
  }
  EXPECT_GT(count_differences(text_mask(dir.file("measured.txt")), text_mask(dir.file("given.txt"))), 100u);
}

}  // namespace
}  // namespace pointvis
