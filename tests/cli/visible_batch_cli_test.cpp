// `pointvis visible --cameras / --colmap`: one mask per view, equal to what a single-view run
// writes for the same camera, the view counts that add them up, and the usage errors.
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

std::vector<std::uint8_t> text_mask(const std::string& path) {
  std::vector<std::uint8_t> mask;
  for (char c : test::read_text(path))
    if (c == '0' || c == '1') mask.push_back(c == '1');
  return mask;
}
std::vector<std::uint8_t> bits_mask(const std::string& path, std::size_t n) {
  const std::string bytes = test::read_text(path);
  EXPECT_EQ(bytes.size(), (n + 7) / 8) << path;
  std::vector<std::uint8_t> mask(n);
  for (std::size_t i = 0; i < n && i / 8 < bytes.size(); ++i)
    mask[i] = (static_cast<unsigned char>(bytes[i / 8]) >> (i % 8)) & 1;
  return mask;
}

// Four cameras around Spot, in both forms of the camera JSON.
std::vector<Camera> ring_cameras(const PointCloud& cloud) {
  const Bounds b = bounding_box(cloud.positions);
  const Vec3d c = 0.5 * (to_double(b.min) + to_double(b.max));
  std::vector<Camera> cams;
  for (int k = 0; k < 4; ++k) {
    const Vec3d eye = c + Vec3d{2.5 * std::sin(1.6 * k), 0.6, 2.5 * std::cos(1.6 * k)};
    cams.push_back(test::look_at(eye, c, 160 + 16 * k, 120));
  }
  return cams;
}

TEST(CliVisibleBatch, EachViewsMaskEqualsTheSingleViewRunAndViewCountsAddUp) {
  test::TempDir dir;
  const std::string model = test::data_path("spot.ply");
  const PointCloud cloud = read_point_cloud(model);
  const std::vector<Camera> cams = ring_cameras(cloud);
  test::write_text(dir.file("cams.json"), test::camera_list_json(cams));

  for (const char* mode : {"surface", "pixel"}) {
    SCOPED_TRACE(mode);
    std::string folder = "views-";
    folder.append(mode);
    const std::string out = dir.file(folder);
    std::string log;
    ASSERT_EQ(pointvis_cli("visible " + shell_quote(model) + " --cameras " + shell_quote(dir.file("cams.json")) + " --out-dir " +
                               shell_quote(out) + " --view-count " + shell_quote(dir.file("count.txt")) + " --mode " + mode + " -q",
                           &log),
              0)
        << log;
    std::vector<std::uint32_t> expected_count(cloud.size(), 0);
    for (std::size_t k = 0; k < cams.size(); ++k) {
      const std::string cam = dir.file("cam" + std::to_string(k) + ".json");
      test::write_text(cam, camera_to_json(cams[k]));
      ASSERT_EQ(pointvis_cli("visible " + shell_quote(model) + " --camera " + shell_quote(cam) + " --mask " + shell_quote(dir.file("one.txt")) +
                                 " --mode " + mode + " -q",
                             &log),
                0)
          << log;
      const std::vector<std::uint8_t> single = text_mask(dir.file("one.txt"));
      char name[32];
      std::snprintf(name, sizeof name, "view_%04zu.bits", k);
      const std::vector<std::uint8_t> batch = bits_mask((fs::path(out) / name).string(), cloud.size());
      ASSERT_EQ(single.size(), cloud.size());
      std::size_t differ = 0, seen = 0;
      for (std::size_t i = 0; i < single.size(); ++i) {
        differ += single[i] != batch[i];
        seen += batch[i];
        expected_count[i] += batch[i];
      }
      EXPECT_EQ(differ, 0u) << "view " << k;
      EXPECT_GT(seen, cloud.size() / 10) << "view " << k;
    }
    const json views = json::parse(test::read_text((fs::path(out) / "views.json").string()));
    ASSERT_EQ(views.at("views").size(), cams.size());
    std::vector<std::uint32_t> count;
    for (const std::string& line : [&] {
           std::vector<std::string> lines;
           std::string text = test::read_text(dir.file("count.txt")), cur;
           for (char c : text)
             if (c == '\n') lines.push_back(cur), cur.clear();
             else cur += c;
           return lines;
         }())
      count.push_back(static_cast<std::uint32_t>(std::stoul(line)));
    EXPECT_EQ(count, expected_count);
  }
}

TEST(CliVisibleBatch, TextMasksColmapCamerasAndAPlyViewCount) {
  test::TempDir dir;
  const std::string model = test::data_path("spot.ply");
  const PointCloud cloud = read_point_cloud(model);
  // A COLMAP model of one PINHOLE camera looking at Spot from +z (world-to-camera: identity
  // rotation, so the camera sits at -t; COLMAP's frame is ours).
  fs::create_directories(dir.file("colmap"));
  test::write_text(dir.file("colmap/cameras.txt"), "1 PINHOLE 200 150 180 180 100 75\n");
  test::write_text(dir.file("colmap/images.txt"), "1 0 1 0 0 0 0 3 1 back.png\n\n2 1 0 0 0 0 0 3 1 front.png\n\n");
  std::string log;
  ASSERT_EQ(pointvis_cli("visible " + shell_quote(model) + " --colmap " + shell_quote(dir.file("colmap")) + " --out-dir " +
                             shell_quote(dir.file("out")) + " --mask-format text --view-count " + shell_quote(dir.file("count.ply")) + " -q",
                         &log),
            0)
      << log;
  const std::vector<std::uint8_t> a = text_mask(dir.file("out/view_0000.mask"));
  const std::vector<std::uint8_t> b = text_mask(dir.file("out/view_0001.mask"));
  ASSERT_EQ(a.size(), cloud.size());
  ASSERT_EQ(b.size(), cloud.size());
  const json views = json::parse(test::read_text(dir.file("out/views.json")));
  EXPECT_EQ(views.at("views").at(0).at("name"), "back.png");
  EXPECT_EQ(views.at("views").at(1).at("name"), "front.png");
  // Two opposite views of a closed model: a point seen by both lies on the silhouette, so few are.
  std::size_t both = 0, any = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    both += a[i] && b[i];
    any += a[i] || b[i];
  }
  EXPECT_GT(any, cloud.size() / 4);
  EXPECT_LT(both * 10, any);
  const PointCloud counted = read_point_cloud(dir.file("count.ply"));
  const auto it = std::find_if(counted.extra.begin(), counted.extra.end(), [](const ScalarAttribute& e) { return e.name == "view_count"; });
  ASSERT_NE(it, counted.extra.end());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(it->values[i], a[i] + b[i]) << i;
}

TEST(CliVisibleBatch, UsageErrorsNameTheProblem) {
  test::TempDir dir;
  const std::string model = shell_quote(test::data_path("spot.ply"));
  test::write_text(dir.file("cams.json"), "[]");
  std::string log;
  EXPECT_EQ(pointvis_cli("visible " + model + " --cameras " + shell_quote(dir.file("cams.json")), &log), 2);
  EXPECT_NE(log.find("--out-dir"), std::string::npos) << log;
  // Bad camera files are bad input (exit 3), named with what is wrong.
  EXPECT_EQ(pointvis_cli("visible " + model + " --cameras " + shell_quote(dir.file("cams.json")) + " --out-dir " + shell_quote(dir.file("o")), &log), 3);
  EXPECT_NE(log.find("empty"), std::string::npos) << log;
  EXPECT_EQ(pointvis_cli("visible " + model + " --out-dir " + shell_quote(dir.file("o")) + " --eye 0,0,3", &log), 2);
  EXPECT_NE(log.find("--cameras"), std::string::npos) << log;
  test::write_text(dir.file("bad.json"), "[{\"width\": 10}]");
  EXPECT_EQ(pointvis_cli("visible " + model + " --cameras " + shell_quote(dir.file("bad.json")) + " --out-dir " + shell_quote(dir.file("o")), &log), 3)
      << log;
  EXPECT_NE(log.find("height"), std::string::npos) << log;
  EXPECT_EQ(pointvis_cli("visible " + model + " --colmap " + shell_quote(dir.file("nowhere")) + " --out-dir " + shell_quote(dir.file("o")), &log), 3)
      << log;
}

std::string write_ring_cameras(const test::TempDir& dir, const PointCloud& cloud) {
  const std::string path = dir.file("cams.json");
  test::write_text(path, test::camera_list_json(ring_cameras(cloud)));
  return path;
}

TEST(CliVisibleBatch, ViewCountWithoutMaskFolder) {
  test::TempDir dir;
  const std::string model = test::data_path("spot.ply");
  const PointCloud cloud = read_point_cloud(model);
  const std::string cams = write_ring_cameras(dir, cloud);
  std::string log;
  ASSERT_EQ(pointvis_cli("visible " + shell_quote(model) + " --cameras " + shell_quote(cams) + " --view-count " +
                             shell_quote(dir.file("count.txt")) + " --stats " + shell_quote(dir.file("stats.json")),
                         &log),
            0)
      << log;
  // The summary counts points, so it prints an integer (issue 9: not "321371.00").
  EXPECT_NE(log.find(" visible per view"), std::string::npos) << log;
  EXPECT_EQ(log.find(".00 visible per view"), std::string::npos) << log;
  const std::string counts = test::read_text(dir.file("count.txt"));
  EXPECT_EQ(static_cast<std::size_t>(std::count(counts.begin(), counts.end(), '\n')), cloud.size());
  const json stats = json::parse(test::read_text(dir.file("stats.json")));
  EXPECT_TRUE(stats.at("complete").get<bool>());
  EXPECT_EQ(stats.at("views_written").get<std::size_t>(), 4u);
  // Nothing to write at all is a usage error.
  EXPECT_EQ(pointvis_cli("visible " + shell_quote(model) + " --cameras " + shell_quote(cams), &log), 2);
  EXPECT_NE(log.find("--out-dir"), std::string::npos) << log;
}

TEST(CliVisibleBatch, AViewThatCannotBeWrittenIsRecordedAsMissing) {
  test::TempDir dir;
  const std::string model = test::data_path("spot.ply");
  const PointCloud cloud = read_point_cloud(model);
  const std::string cams = write_ring_cameras(dir, cloud);
  // A folder where view 2's mask goes: that write fails, the ones before it do not.
  fs::create_directories(dir.file("out/view_0002.bits"));
  std::string log;
  const int code = pointvis_cli("visible " + shell_quote(model) + " --cameras " + shell_quote(cams) + " --out-dir " +
                                    shell_quote(dir.file("out")) + " --view-count " + shell_quote(dir.file("count.txt")) +
                                    " --threads 1",
                                &log);
  EXPECT_EQ(code, 4) << log;
  EXPECT_NE(log.find("view_0002.bits"), std::string::npos) << log;
  const json views = json::parse(test::read_text(dir.file("out/views.json")));
  EXPECT_FALSE(views.at("complete").get<bool>());
  EXPECT_EQ(views.at("views").at(2).at("status"), "failed");
  EXPECT_EQ(views.at("failures").at(0).at("view"), 2);
  EXPECT_NE(views.at("failures").at(0).at("error").get<std::string>().find("view_0002.bits"), std::string::npos);
  // The masks are written on a thread of their own, so view 3 may have been computed, and its
  // mask written, before view 2's write failed; or refused after it ("failed"), or not run. Each
  // view is done exactly where its mask is there, and the summary counts those.
  std::size_t done = 0;
  for (int k = 0; k < 4; ++k) {
    const bool is_done = !views.at("views").at(k).contains("status");
    EXPECT_EQ(is_done, k != 2 && fs::is_regular_file(dir.file("out/view_000" + std::to_string(k) + ".bits"))) << k;
    done += is_done;
  }
  EXPECT_TRUE(fs::is_regular_file(dir.file("out/view_0000.bits")));
  EXPECT_TRUE(fs::is_regular_file(dir.file("out/view_0001.bits")));
  EXPECT_EQ(views.at("views_written").get<std::size_t>(), done);
  EXPECT_NE(log.find(std::to_string(done) + " of 4 views done, " + std::to_string(4 - done) + " missing"), std::string::npos)
      << log;
  // A count over some of the views would be a wrong answer: not written.
  EXPECT_FALSE(fs::exists(dir.file("count.txt")));
}

TEST(CliVisibleBatch, TheMemoryBudgetRunsFewerViewsAtOnceAndSaysSo) {
  test::TempDir dir;
  const std::string model = test::data_path("spot.ply");
  // Two views of 600 x 600 pixels need about 4.7 MiB each in surface mode: one fits in 5 MiB.
  const Bounds box = bounding_box(read_point_cloud(model).positions);
  const std::string cams = dir.file("cams.json");
  test::write_text(cams, test::camera_list_json({frame_bounds(box.min, box.max, 600, 600),
                                                  frame_bounds(box.min, box.max, 600, 600, 40, {1, 0, 0})}));
  std::string log;
  ASSERT_EQ(pointvis_cli("visible " + shell_quote(model) + " --cameras " + shell_quote(cams) + " --out-dir " +
                             shell_quote(dir.file("out")) + " --threads 4 --memory-budget 5M",
                         &log),
            0)
      << log;
  EXPECT_NE(log.find("warning: the memory budget of 5.0 MiB holds the working memory of 1 view at once"), std::string::npos)
      << log;
  EXPECT_NE(log.find("running 1 at a time instead of 2"), std::string::npos) << log;
  const json views = json::parse(test::read_text(dir.file("out/views.json")));
  EXPECT_EQ(views.at("settings").at("concurrent_views"), 1);
}

}  // namespace
}  // namespace pointvis
