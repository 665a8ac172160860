// The error image's layers: found points shaded, every miss blue over them, false claims red on top
// of everything.
#include "pointvis/eval.h"

#include <gtest/gtest.h>

#include <set>

#include "test_support.h"

namespace pointvis {
namespace {

TEST(EvalErrorImage, ColoursEachClassAndKeepsFalseClaimsOnTop) {
  const Camera camera = test::look_at({0, 0, 5}, {0, 0, 0}, 64, 64, 60);
  const std::vector<Vec3f> positions{
      {0, 0, 0},     // 0 true positive
      {0, 0, -1},    // 1 false positive, straight behind 0
      {0.5f, 0, 0},  // 2 false negative, alone
      {-0.5f, 0, 0}, // 3 true positive
      {0, 0.5f, 0},  // 4 false negative ...
      {0, 0.5f, 0.01f},  // 5 ... in the pixel of a true positive
  };
  const std::vector<Vec3f> normals(positions.size(), Vec3f{0, 0, 1});
  const std::vector<std::uint8_t> predicted{1, 1, 0, 1, 0, 1};
  const std::vector<std::uint8_t> truth{1, 0, 1, 1, 1, 1};
  ErrorImageSettings settings;
  const Image image = error_image(camera, {positions, normals, {}}, predicted, truth, settings);
  auto colour_at = [&](Vec3f p) {
    const long long pixel = pixel_of(camera, to_double(p));
    EXPECT_GE(pixel, 0);
    return image.at(static_cast<int>(pixel % 64), static_cast<int>(pixel / 64));
  };
  EXPECT_EQ(colour_at(positions[0]), settings.false_positive);  // drawn over the found point in front
  EXPECT_EQ(colour_at(positions[2]), settings.false_negative);
  const Rgb8 found = colour_at(positions[3]);
  for (Rgb8 other : {settings.background, settings.false_negative, settings.false_positive}) EXPECT_NE(found, other);
  EXPECT_EQ(colour_at(positions[5]), settings.false_negative);  // the miss shows over the found point
  EXPECT_EQ(image.at(0, 0), settings.background);
}

// Issue 9: a one-point-per-pixel operator misses the second point of every pixel; each of those
// misses must show, not only the ones in pixels where nothing was found.
TEST(EvalErrorImage, EveryMissShowsAlsoInPixelsWithAFoundPoint) {
  const Camera camera = test::look_at({0, 0, 5}, {0, 0, 0}, 48, 48, 30);
  std::vector<Vec3f> positions;
  std::vector<std::uint8_t> predicted, truth;
  std::set<long long> missed_pixels;
  for (int y = 10; y < 30; ++y)
    for (int x = 8; x < 40; x += 2) {  // every other pixel of a block: two points in each
      for (int k = 0; k < 2; ++k) {
        // The miss lies just behind the found point, as the loser of a depth test does.
        const Vec3d p = unproject(camera, x + 0.3 + 0.4 * k, y + 0.5, 5.0 + 0.001 * k);
        positions.push_back(to_float(p));
        predicted.push_back(k == 0);
        truth.push_back(1);
        if (k == 1) missed_pixels.insert(pixel_of(camera, p));
      }
    }
  const std::vector<Vec3f> normals(positions.size(), Vec3f{0, 0, 1});
  ErrorImageSettings settings;
  const Image image = error_image(camera, {positions, normals, {}}, predicted, truth, settings);
  std::size_t blue = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) blue += image.at(x, y) == settings.false_negative;
  EXPECT_EQ(blue, missed_pixels.size());
  EXPECT_EQ(missed_pixels.size(), 20u * 16u);
}

}  // namespace
}  // namespace pointvis
