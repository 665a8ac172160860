// The test helpers' own contracts, where tests rely on more than their plain use shows
// (test_support.h).
#include <gtest/gtest.h>

#include <filesystem>
#include <optional>
#include <utility>

#include "test_support.h"

namespace pointvis {
namespace {

TEST(TempDir, MovingHandsTheFolderOnAndTheLastOwnerRemovesIt) {
  std::filesystem::path folder;
  {
    std::optional<test::TempDir> second;
    {
      test::TempDir first;
      folder = first.path();
      test::write_text(first.file("kept.txt"), "kept");
      second.emplace(std::move(first));
    }  // `first` dies holding no folder
    EXPECT_EQ(second->path(), folder);
    EXPECT_EQ(test::read_text(second->file("kept.txt")), "kept");
  }
  EXPECT_FALSE(std::filesystem::exists(folder));
}

// The grazing-floor scene's truth, on points placed by hand: from an eye on the +z axis at the
// ball's height, the floor just behind the ball is hidden, the floor in front and beside it seen,
// and of the ball only its near side.
TEST(BallOnAFloor, TruthByConstruction) {
  test::BallOnAFloor scene = test::ball_on_a_floor(0, 1, 0, 1);
  ASSERT_EQ(scene.cloud.size(), 0u);
  scene.cloud.positions = {{0, 0, -0.5f}, {0, 0, 1}, {1.5f, 0, -0.5f}, {0, 0.3f, 0.3f}, {0, 0.3f, -0.3f}};
  const Vec3d eye{0, 0.3, 4};
  EXPECT_TRUE(scene.on_floor(0));
  EXPECT_FALSE(scene.on_floor(3));
  EXPECT_FALSE(scene.visible_from(eye, 0));  // the ray to the eye passes through the ball
  EXPECT_TRUE(scene.visible_from(eye, 1));   // in front of it
  EXPECT_TRUE(scene.visible_from(eye, 2));   // beside it
  EXPECT_TRUE(scene.visible_from(eye, 3));   // the ball's near side
  EXPECT_FALSE(scene.visible_from(eye, 4));  // its far side
}

}  // namespace
}  // namespace pointvis
