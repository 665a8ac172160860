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

}  // namespace
}  // namespace pointvis
