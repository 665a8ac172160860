// write_png / read_image: lossless round trip, atomic failure, and errors naming the file.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/render.h"
#include "test_support.h"

namespace pointvis {
namespace {

// Every channel different from its neighbours, so a swapped channel, row or column shows.
Image test_pattern(int width, int height) {
  Image image;
  image.width = width;
  image.height = height;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      image.rgb.push_back(static_cast<std::uint8_t>(x * 7 + y * 3));
      image.rgb.push_back(static_cast<std::uint8_t>(x * 11 + y * 13 + 1));
      image.rgb.push_back(static_cast<std::uint8_t>((x ^ y) * 5 + 2));
    }
  return image;
}

using test::expect_error;

bool folder_is_empty(const std::filesystem::path& folder) {
  return std::filesystem::directory_iterator(folder) == std::filesystem::directory_iterator();
}

TEST(ImageIo, PngRoundTripKeepsEveryPixel) {
  test::TempDir dir;
  for (auto [w, h] : {std::pair{37, 23}, {1, 1}, {1, 9}, {300, 2}}) {
    const Image image = test_pattern(w, h);
    const std::string path = dir.file("pattern.png");
    write_png(path, image);
    const Image back = read_image(path);
    EXPECT_EQ(back.width, w);
    EXPECT_EQ(back.height, h);
    EXPECT_EQ(back.rgb, image.rgb) << w << "x" << h;
  }
}

TEST(ImageIo, WritePngOverwritesAndLeavesNoTemporaryFile) {
  test::TempDir dir;
  const std::string path = dir.file("a.png");
  write_png(path, test_pattern(4, 4));
  write_png(path, test_pattern(5, 3));
  EXPECT_EQ(read_image(path).rgb, test_pattern(5, 3).rgb);
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 1u);
}

TEST(ImageIo, WritePngWhereNoFolderCanBeMadeThrowsWriteFailedAndLeavesNothing) {
  test::TempDir dir;
  test::write_text(dir.file("a_file"), "x");  // missing folders are created, but not over a file
  const std::string path = (dir.path() / "a_file" / "sub" / "out.png").string();
  const Error e = expect_error(ErrorKind::write_failed, [&] { write_png(path, test_pattern(3, 3)); });
  EXPECT_NE(std::string(e.what()).find("out.png"), std::string::npos) << e.what();
  EXPECT_EQ(test::read_text(dir.file("a_file")), "x");
}

TEST(ImageIo, WritePngCreatesMissingFolders) {
  test::TempDir dir;
  const std::string path = (dir.path() / "new" / "folder" / "out.png").string();
  write_png(path, test_pattern(3, 3));
  EXPECT_EQ(read_image(path).rgb, test_pattern(3, 3).rgb);
}

TEST(ImageIo, WritePngRejectsEmptyOrMisSizedImages) {
  test::TempDir dir;
  const std::string path = dir.file("bad.png");
  expect_error(ErrorKind::bad_argument, [&] { write_png(path, Image{}); });
  Image short_image = test_pattern(4, 4);
  short_image.rgb.pop_back();
  expect_error(ErrorKind::bad_argument, [&] { write_png(path, short_image); });
  EXPECT_TRUE(folder_is_empty(dir.path()));
}

TEST(ImageIo, ReadImageOfNonImageThrowsBadInputNamingTheFile) {
  test::TempDir dir;
  const std::string path = dir.file("not_an_image.png");
  test::write_text(path, "this is plain text, not a PNG\n");
  const Error e = expect_error(ErrorKind::bad_input, [&] { read_image(path); });
  EXPECT_EQ(e.where().file, path);
  EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
}

TEST(ImageIo, ReadImageOfTruncatedPngThrowsBadInput) {
  test::TempDir dir;
  const std::string path = dir.file("whole.png");
  write_png(path, test_pattern(64, 64));
  const std::string bytes = test::read_text(path);
  const std::string cut = dir.file("cut.png");
  test::write_text(cut, bytes.substr(0, bytes.size() / 2));
  const Error e = expect_error(ErrorKind::bad_input, [&] { read_image(cut); });
  EXPECT_NE(std::string(e.what()).find(cut), std::string::npos) << e.what();
  test::write_text(cut, "");
  expect_error(ErrorKind::bad_input, [&] { read_image(cut); });
}

TEST(ImageIo, ReadImageOfMissingFileThrowsBadInput) {
  test::TempDir dir;
  const std::string path = dir.file("missing.png");
  const Error e = expect_error(ErrorKind::bad_input, [&] { read_image(path); });
  EXPECT_NE(std::string(e.what()).find("missing.png"), std::string::npos) << e.what();
}

}  // namespace
}  // namespace pointvis
