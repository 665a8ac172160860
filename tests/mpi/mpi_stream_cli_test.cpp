// `mpirun -n R pointvis visible ... --stream` (src/mpi/, built with POINTVIS_MPI): the mask files
// of every run with R = 1..4 processes, split by points or by views, must be byte for byte those of
// the single-process streamed run; a failure on one process must end every process with no output.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "pointvis/pointvis.h"
#include "stream/stream_test_support.h"
#include "test_support.h"

namespace pointvis {
namespace {

using test::shell_quote;
namespace fs = std::filesystem;
using nlohmann::json;

int mpirun(int ranks, const std::string& args, std::string* out) {
  return test::run_command(std::string(POINTVIS_MPIEXEC) + " --oversubscribe --allow-run-as-root -n " + std::to_string(ranks) +
                               " " + shell_quote(test::cli_path()) + " " + args,
                           out);
}

class MpiStream : public ::testing::Test {
 protected:
  void SetUp() override {
    // 40,003 points (not a multiple of 8 or of any R), some exact duplicates, normals.
    PointCloud cloud = test::random_sphere({0, 0, 0}, 1, 40000, 11);
    for (std::size_t i = 0; i < 3; ++i) {
      cloud.positions.push_back(cloud.positions[i * 977]);
      cloud.normals.push_back(cloud.normals[i * 977]);
    }
    write_ply(dir.file("cloud.ply"), cloud);
    const Bounds b = bounding_box(cloud.positions);
    std::vector<Camera> cams;
    for (Vec3d d : {Vec3d{0, 0, 1}, Vec3d{1, 0.5, 0}, Vec3d{0, -1, 0.3}, Vec3d{-1, 0.2, -1}, Vec3d{0.4, 0.4, -1}})
      cams.push_back(frame_bounds(b.min, b.max, 96, 80, 40, d));
    test::write_text(dir.file("cams.json"), test::camera_list_json(cams));
    views = cams.size();
  }
  std::string run_args(const std::string& out_dir, const std::string& extra) const {
    return "visible " + shell_quote(dir.file("cloud.ply")) + " --cameras " + shell_quote(dir.file("cams.json")) +
           " --out-dir " + shell_quote(out_dir) + " --stream -q --chunk-points 3000 --threads 1 " + extra;
  }
  void expect_same_files(const std::string& a, const std::string& b) const {
    for (std::size_t k = 0; k < views; ++k) {
      char name[32];
      std::snprintf(name, sizeof name, "/view_%04zu.bits", k);
      ASSERT_TRUE(fs::exists(b + name)) << b + name;
      EXPECT_EQ(test::read_text(a + name), test::read_text(b + name)) << name;
    }
    const json ja = json::parse(test::read_text(a + "/views.json")), jb = json::parse(test::read_text(b + "/views.json"));
    for (std::size_t k = 0; k < views; ++k) EXPECT_EQ(ja["views"][k]["stats"]["visible"], jb["views"][k]["stats"]["visible"]);
    EXPECT_EQ(ja["settings"]["point_spacing"], jb["settings"]["point_spacing"]);
  }
  test::TempDir dir;
  std::size_t views = 0;
};

TEST_F(MpiStream, EveryProcessCountGivesTheSingleProcessMasks) {
  for (const char* mode : {"surface", "pixel"}) {
    SCOPED_TRACE(mode);
    const std::string m = std::string("--mode ") + mode;
    const std::string single = dir.file(std::string("single_") + mode);
    std::string out;
    ASSERT_EQ(test::pointvis_cli(run_args(single, m), &out), 0) << out;
    // Surface mode on 1 to 4 processes; pixel mode on 2 (points) and 3 (views). Each mpirun takes a
    // second or two here, so not every combination.
    const bool surface = std::string(mode) == "surface";
    for (int ranks = 1; ranks <= 4; ++ranks)
      for (const char* split : {"points", "views"}) {
        const bool views_run = std::string(split) == "views";
        if (surface ? views_run : (views_run ? ranks != 3 : ranks != 2)) continue;
        SCOPED_TRACE(std::to_string(ranks) + " processes, by " + split);
        const std::string got = dir.file(std::string("mpi_") + mode + std::to_string(ranks) + split);
        ASSERT_EQ(mpirun(ranks, run_args(got, m + " --distribute " + split), &out), 0) << out;
        expect_same_files(single, got);
        const json j = json::parse(test::read_text(got + "/views.json"));
        EXPECT_EQ(j["mpi"]["processes"], ranks);
        EXPECT_EQ(j["mpi"]["distribution"], ranks == 1 ? "points" : split);
        if (!views_run) {
          EXPECT_EQ(j["mpi"]["bytes_allreduced"], views * 96 * 80 * (surface ? 12 : 8));
        }
      }
  }
}

TEST_F(MpiStream, AFailureOnOneProcessLeavesNoOutput) {
  // A coordinate no float holds in the last process's points.
  test::write_ply_with_a_bad_vertex(dir.file("cloud.ply"), read_point_cloud(dir.file("cloud.ply")), 39000);
  std::string out;
  EXPECT_NE(mpirun(3, run_args(dir.file("bad"), "--distribute points"), &out), 0);
  EXPECT_NE(out.find("39000"), std::string::npos) << out;
  EXPECT_NE(out.find("does not fit a 32-bit float"), std::string::npos) << out;
  EXPECT_NE(out.find("another process"), std::string::npos) << out;
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir.file("bad"))) {
    ++files;
    ADD_FAILURE() << "left behind: " << e.path();
  }
  EXPECT_EQ(files, 0u);
}

}  // namespace
}  // namespace pointvis
