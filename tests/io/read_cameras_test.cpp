// read_cameras (src/io/read_cameras.cpp): every camera file by what it is, one call.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "pointvis/camera_io.h"
#include "pointvis/colmap.h"
#include "pointvis/error.h"
#include "test_support.h"

namespace pointvis {
namespace {

namespace fs = std::filesystem;

TEST(ReadCameras, ColmapFoldersAndFilesOfEitherForm) {
  const CameraSet binary = read_cameras(test::corpus_path("colmap/binary_model"));
  EXPECT_EQ(binary.format, CameraFileFormat::colmap_binary);
  ASSERT_EQ(binary.cameras.size(), 5u);
  EXPECT_EQ(binary.cameras[0].name, read_colmap_binary(test::corpus_path("colmap/binary_model")).images[0].name);
  const CameraSet text = read_cameras(test::corpus_path("colmap/text_model/images.txt"));
  EXPECT_EQ(text.format, CameraFileFormat::colmap_text);
  EXPECT_EQ(text.cameras.size(), 5u);
  EXPECT_EQ(read_cameras(test::corpus_path("colmap/binary_model/cameras.bin")).cameras.size(), 5u);
  // A project folder with the model in sparse/0.
  test::TempDir dir;
  fs::create_directories(dir.path() / "sparse" / "0");
  for (const char* f : {"cameras.bin", "images.bin"})
    fs::copy_file(fs::path(test::corpus_path("colmap/binary_model")) / f, dir.path() / "sparse" / "0" / f);
  EXPECT_EQ(read_cameras(dir.path().string()).cameras.size(), 5u);
}

TEST(ReadCameras, CameraJsonWithNames) {
  test::TempDir dir;
  const std::string path = dir.file("views.json");
  test::write_text(path, R"({"cameras":[{"name":"front","width":8,"height":8,"eye":[0,0,3],"target":[0,0,0]},
                                        {"width":8,"height":8,"eye":[3,0,0],"target":[0,0,0]}]})");
  const CameraSet set = read_cameras(path);
  EXPECT_EQ(set.format, CameraFileFormat::camera_json);
  ASSERT_EQ(set.cameras.size(), 2u);
  EXPECT_EQ(set.cameras[0].name, "front");
  EXPECT_EQ(set.cameras[1].name, "");
}

TEST(ReadCameras, AnythingElseListsWhatIsRead) {
  test::TempDir dir;
  const std::string path = dir.file("cams.yaml");
  test::write_text(path, "cameras: []\n");
  try {
    read_cameras(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_EQ(e.where().file, path);
    EXPECT_NE(std::string(e.what()).find("COLMAP model folder"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("NeRF transforms.json"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_cameras(dir.file("absent.json")), Error);
  EXPECT_THROW(read_cameras(dir.path().string()), Error);  // a folder without a model
}

}  // namespace
}  // namespace pointvis
