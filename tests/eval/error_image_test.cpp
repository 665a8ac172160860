// The error image's layers: found points shaded, misses blue where nothing was found, false claims
// red on top of everything.
#include "pointvis/eval.h"

#include <gtest/gtest.h>

namespace pointvis {
namespace {

TEST(EvalErrorImage, ColoursEachClassAndKeepsFalseClaimsOnTop) {
  LookAt la;
  la.eye = {0, 0, 5};
  la.target = {0, 0, 0};
  la.fov_y_deg = 60;
  la.width = la.height = 64;
  const Camera camera = make_look_at_camera(la);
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
  EXPECT_EQ(colour_at(positions[5]), found);  // same normal, same shading; the miss stays hidden
  EXPECT_EQ(image.at(0, 0), settings.background);
}

}  // namespace
}  // namespace pointvis
