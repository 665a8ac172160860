// `pointvis visible` with one camera runs the fast path (compute_visible_mask, through
// compute_visible_masks); its mask, in the text file and the PLY property, must be the staged
// reference's (compute_visibility) entry by entry, in both modes, with the cloud's normals and with
// normals the command estimates.
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace pointvis
