// Progress lines (cli/progress.cpp, issue 9): with --progress, each long step of visible, render,
// normals and the streamed visible ends in a line naming it, its count and its time, in a log as on
// a terminal; without it (stderr here is a pipe, no terminal) and with --quiet, none.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "pointvis/pointvis.h"
#include "test_support.h"

namespace pointvis {
namespace {

using test::pointvis_cli;
using test::shell_quote;

// The inputs in a folder of their own.
struct Inputs {
  test::TempDir dir;
  std::string cloud, cameras;
  std::size_t points = 0;
};

// Spot without its normals (a scan's usual state: every step runs), and two cameras around it.
Inputs make_inputs() {
  Inputs in;
  PointCloud spot = read_point_cloud(test::data_path("spot.ply"));
  spot.normals.clear();
  in.points = spot.size();
  in.cloud = in.dir.file("spot.ply");
  write_ply(in.cloud, spot);
  const Bounds b = bounding_box(spot.positions);
  const Vec3d c = 0.5 * (to_double(b.min) + to_double(b.max));
  in.cameras = in.dir.file("cams.json");
  test::write_text(in.cameras, test::camera_list_json({test::look_at(c + Vec3d{0, 0.5, 2.5}, c, 96, 72),
                                                        test::look_at(c + Vec3d{2.5, 0.5, 0}, c, 96, 72)}));
  return in;
}

bool has(const std::string& output, const std::string& text) { return output.find(text) != std::string::npos; }

TEST(ProgressCli, EachLongStepOfVisibleEndsInALineWithProgress) {
  const Inputs in = make_inputs();
  const std::string n = std::to_string(in.points);
  const std::string args = "visible " + shell_quote(in.cloud) + " --cameras " + shell_quote(in.cameras) +
                           " --view-count " + shell_quote(in.dir.file("count.txt"));
  std::string output;
  ASSERT_EQ(pointvis_cli(args + " --progress", &output), 0) << output;
  EXPECT_TRUE(has(output, "pointvis: normals " + n + "/" + n + " in ")) << output;
  EXPECT_TRUE(has(output, "pointvis: point spacing " + n + "/" + n + " in ")) << output;
  EXPECT_TRUE(has(output, "pointvis: spatial order " + n + "/" + n + " in ")) << output;
  EXPECT_TRUE(has(output, "pointvis: views 2/2 in ")) << output;
  EXPECT_LT(output.find("pointvis: normals"), output.find("pointvis: views")) << "in the order they run\n" << output;
  EXPECT_FALSE(has(output, "\r")) << "a log gets whole lines, never a line redrawn in place\n" << output;

  // Not a terminal and no --progress: the summary alone. --quiet wins over --progress.
  ASSERT_EQ(pointvis_cli(args, &output), 0) << output;
  EXPECT_FALSE(has(output, "pointvis: normals")) << output;
  EXPECT_FALSE(has(output, "pointvis: views")) << output;
  ASSERT_EQ(pointvis_cli(args + " --progress --quiet", &output), 0) << output;
  EXPECT_EQ(output, "") << output;

  // One view: the estimate and the view.
  ASSERT_EQ(pointvis_cli("visible " + shell_quote(in.cloud) + " --eye 0,0.5,3 --target 0,0,0 --mask " +
                             shell_quote(in.dir.file("m.txt")) + " --progress",
                         &output),
            0)
      << output;
  EXPECT_TRUE(has(output, "pointvis: normals " + n + "/" + n + " in ")) << output;
  EXPECT_TRUE(has(output, "pointvis: views 1/1 in ")) << output;
}

TEST(ProgressCli, RenderNormalsAndTheStreamedRunReportTheirSteps) {
  const Inputs in = make_inputs();
  const std::string n = std::to_string(in.points);
  std::string output;
  ASSERT_EQ(pointvis_cli("render " + shell_quote(in.cloud) + " --cameras " + shell_quote(in.cameras) + " --out-dir " +
                             shell_quote(in.dir.file("images")) + " --progress",
                         &output),
            0)
      << output;
  EXPECT_TRUE(has(output, "pointvis: normals " + n + "/" + n + " in ")) << output;
  EXPECT_TRUE(has(output, "pointvis: views 2/2 in ")) << output;

  ASSERT_EQ(pointvis_cli("normals " + shell_quote(in.cloud) + " -o " + shell_quote(in.dir.file("n.ply")) + " --progress",
                         &output),
            0)
      << output;
  EXPECT_TRUE(has(output, "pointvis: normals " + n + "/" + n + " in ")) << output;

  ASSERT_EQ(pointvis_cli("visible --stream " + shell_quote(in.cloud) + " --cameras " + shell_quote(in.cameras) +
                             " --out-dir " + shell_quote(in.dir.file("masks")) + " --progress",
                         &output),
            0)
      << output;
  EXPECT_TRUE(has(output, "pointvis: point spacing " + n + "/" + n + " in ")) << output;
  EXPECT_TRUE(has(output, "pointvis: depth pass " + n + "/" + n + " in ")) << output;
  EXPECT_TRUE(has(output, "pointvis: mask pass " + n + "/" + n + " in ")) << output;
}

}  // namespace
}  // namespace pointvis
