// `pointvis visible --stream` and `pointvis sample -n N -o X.ply` (streamed): the masks of the
// in-memory runs for the same cloud (file order), the automatic choice under --memory-budget, and
// the usage errors.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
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

std::vector<Camera> three_views(const PointCloud& cloud) {
  const Bounds b = bounding_box(cloud.positions);
  std::vector<Camera> cams;
  for (Vec3d dir : {Vec3d{0, 0.3, 1}, Vec3d{1, 0.2, -0.3}, Vec3d{-0.5, 1, 0.5}})
    cams.push_back(frame_bounds(b.min, b.max, 128, 112, 40, dir));
  return cams;
}

// The bits of a --mask-format bits file, one byte per point.
std::vector<std::uint8_t> bits_mask(const std::string& path, std::size_t n) {
  const std::string bytes = test::read_text(path);
  EXPECT_EQ(bytes.size(), (n + 7) / 8) << path;
  std::vector<std::uint8_t> mask(n);
  for (std::size_t i = 0; i < n && i / 8 < bytes.size(); ++i) mask[i] = (static_cast<unsigned char>(bytes[i / 8]) >> (i % 8)) & 1;
  return mask;
}

TEST(CliVisibleStream, MasksAreThoseOfTheLibraryInFileOrder) {
  test::TempDir dir;
  // A sampled cloud with normals, streamed by `sample` itself.
  std::string out;
  ASSERT_EQ(pointvis_cli("sample " + shell_quote(test::data_path("spot.ply")) + " -n 30000 -o " +
                             shell_quote(dir.file("spot.ply")) + " -q",
                         &out),
            0)
      << out;
  const PointCloud cloud = read_point_cloud(dir.file("spot.ply"));
  SampleSettings sample;
  sample.count = 30000;
  EXPECT_EQ(cloud.positions, sample_mesh(read_mesh(test::data_path("spot.ply")), sample).positions);
  const std::vector<Camera> cams = three_views(cloud);
  test::write_text(dir.file("cams.json"), test::camera_list_json(cams));
  test::write_text(dir.file("cam.json"), camera_to_json(cams[1]));
  const double spacing = estimate_point_spacing(cloud.positions);
  for (const char* mode : {"surface", "pixel"}) {
    SCOPED_TRACE(mode);
    const std::string m = std::string(" --mode ") + mode;
    const std::string outdir = dir.file(std::string("masks_") + mode);
    ASSERT_EQ(pointvis_cli("visible " + shell_quote(dir.file("spot.ply")) + " --cameras " + shell_quote(dir.file("cams.json")) +
                               " --out-dir " + shell_quote(outdir) + " --stream --chunk-points 4000 -q" + m,
                           &out),
              0)
        << out;
    VisibilitySettings s;
    s.mode = std::string(mode) == "pixel" ? VisibilityMode::pixel : VisibilityMode::surface;
    s.point_spacing = spacing;
    VisibilityScratch scratch;
    const json views = json::parse(test::read_text(outdir + "/views.json"));
    EXPECT_EQ(views["points"], cloud.size());
    EXPECT_EQ(views["stream"]["file_passes"], std::string(mode) == "surface" ? 3 : 2);
    if (std::string(mode) == "surface") {
      EXPECT_DOUBLE_EQ(views["settings"]["point_spacing"].get<double>(), spacing);
    }
    for (std::size_t k = 0; k < cams.size(); ++k) {
      std::vector<std::uint8_t> mask(cloud.size());
      const VisibilityStats st = compute_visible_mask(cams[k], view(cloud), s, mask, scratch);
      char name[32];
      std::snprintf(name, sizeof name, "/view_%04zu.bits", k);
      EXPECT_EQ(bits_mask(outdir + name, cloud.size()), mask) << "view " << k;
      EXPECT_EQ(views["views"][k]["visible"], st.visible);
    }
    // One camera, text mask: the in-memory single-view run's file, byte for byte.
    ASSERT_EQ(pointvis_cli("visible " + shell_quote(dir.file("spot.ply")) + " --camera " + shell_quote(dir.file("cam.json")) +
                               " --mask " + shell_quote(dir.file("mem.txt")) + " -q" + m,
                           &out),
              0)
        << out;
    ASSERT_EQ(pointvis_cli("visible " + shell_quote(dir.file("spot.ply")) + " --camera " + shell_quote(dir.file("cam.json")) +
                               " --mask " + shell_quote(dir.file("stream.txt")) + " --stats " +
                               shell_quote(dir.file("stream.json")) + " --stream -q" + m,
                           &out),
              0)
        << out;
    EXPECT_EQ(test::read_text(dir.file("stream.txt")), test::read_text(dir.file("mem.txt")));
    EXPECT_TRUE(json::parse(test::read_text(dir.file("stream.json"))).contains("stream"));
  }
}

// Every view's file stays open while a streamed batch runs: 200 views under a soft limit of 96
// open files (far below what they need; most systems' default is 1024, so 1,020 views failed there
// at their 1,020th file) run, the limit raised up to the hard one; with the hard limit at 96 too, the
// run fails before any file is made, saying how many it needs.
TEST(CliVisibleStream, ManyViewsRaiseTheOpenFileLimitOrFailBeforeTheyStart) {
  test::TempDir dir;
  const std::string spot = test::data_path("spot.ply");
  const Bounds b = bounding_box(read_point_cloud(spot).positions);
  std::vector<Camera> cams;
  for (int k = 0; k < 200; ++k) {
    const double a = 0.0314 * k;
    cams.push_back(frame_bounds(b.min, b.max, 24, 24, 40, Vec3d{std::cos(a), 0.3, std::sin(a)}));
  }
  test::write_text(dir.file("cams.json"), test::camera_list_json(cams));
  const std::string run = shell_quote(test::cli_path()) + " visible " + shell_quote(spot) + " --stream --cameras " +
                          shell_quote(dir.file("cams.json")) + " --out-dir ";
  std::string log;
  ASSERT_EQ(test::run_command("ulimit -S -n 96 && " + run + shell_quote(dir.file("soft")), &log), 0) << log;
  std::size_t files = 0;
  for (const auto& entry : fs::directory_iterator(dir.file("soft"))) files += entry.path().extension() == ".bits";
  EXPECT_EQ(files, cams.size());
  EXPECT_EQ(test::run_command("ulimit -n 96 && " + run + shell_quote(dir.file("hard")), &log), 4) << log;
  EXPECT_NE(log.find("200 files written at once need"), std::string::npos) << log;
  EXPECT_NE(log.find("ulimit -n"), std::string::npos) << log;
  EXPECT_TRUE(fs::is_empty(dir.file("hard")));  // no mask, no temporary
}

TEST(CliVisibleStream, ChosenWhenTheCloudWouldNotFitTheBudget) {
  test::TempDir dir;
  const PointCloud cloud = test::random_sphere({0, 0, 0}, 1, 20000, 3);
  write_ply(dir.file("s.ply"), cloud);
  test::write_text(dir.file("cam.json"), camera_to_json(three_views(cloud)[0]));
  std::string out;
  const std::string base = "visible " + shell_quote(dir.file("s.ply")) + " --camera " + shell_quote(dir.file("cam.json")) +
                           " --mask " + shell_quote(dir.file("m.txt"));
  ASSERT_EQ(pointvis_cli(base + " --memory-budget 1M", &out), 0) << out;
  EXPECT_NE(out.find("streaming it"), std::string::npos) << out;
  EXPECT_NE(out.find("streamed"), std::string::npos) << out;
  const std::string streamed = test::read_text(dir.file("m.txt"));
  ASSERT_EQ(pointvis_cli(base + " --memory-budget 4G", &out), 0) << out;
  EXPECT_EQ(out.find("stream"), std::string::npos) << out;
  EXPECT_EQ(test::read_text(dir.file("m.txt")), streamed);
  EXPECT_EQ(pointvis_cli(base + " --memory-budget lots", &out), 2) << out;
}

TEST(CliVisibleStream, UsageErrors) {
  test::TempDir dir;
  const PointCloud cloud = test::random_sphere({0, 0, 0}, 1, 100, 3);
  write_ply(dir.file("s.ply"), cloud);
  test::write_text(dir.file("cam.json"), camera_to_json(three_views(cloud)[0]));
  const std::string in = "visible " + shell_quote(dir.file("s.ply")) + " --stream ";
  std::string out;
  EXPECT_EQ(pointvis_cli(in + "--camera " + shell_quote(dir.file("cam.json")) + " -o " + shell_quote(dir.file("o.ply")), &out), 2) << out;
  EXPECT_NE(out.find("--stream does not hold"), std::string::npos) << out;
  EXPECT_EQ(pointvis_cli(in + "--eye 0,0,5 --mask " + shell_quote(dir.file("m.txt")), &out), 2) << out;  // no --target
  EXPECT_EQ(pointvis_cli(in + "--camera " + shell_quote(dir.file("cam.json")), &out), 2) << out;       // nothing to write
  EXPECT_FALSE(fs::exists(dir.file("o.ply")));
#if !defined(POINTVIS_MPIEXEC)
  // A build without MPI started by mpirun as one of several copies refuses rather than have every
  // copy write every output.
  EXPECT_EQ(test::run_command("OMPI_COMM_WORLD_SIZE=2 " + shell_quote(test::cli_path()) + " " + in + "--camera " +
                                  shell_quote(dir.file("cam.json")) + " --mask " + shell_quote(dir.file("m.txt")),
                              &out),
            2)
      << out;
  EXPECT_NE(out.find("POINTVIS_MPI"), std::string::npos) << out;
#endif
}

}  // namespace
}  // namespace pointvis
