// Files written on a thread of their own (src/io/file_write_queue.cpp): every file whole and in
// place as write_file_atomic leaves it, each folder's stale temporaries removed at its first file,
// and a failure reported with its tag and refusing the writes after it.
#include <gtest/gtest.h>
#include <sys/time.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/files.h"
#include "test_support.h"

namespace pointvis {
namespace {

namespace fs = std::filesystem;

using test::names_in;

void make_stale(const std::string& path) {
  test::write_text(path, "left by a killed run");
  struct timeval times[2];
  gettimeofday(&times[0], nullptr);
  times[0].tv_sec -= 60;
  times[1] = times[0];
  ASSERT_EQ(::utimes(path.c_str(), times), 0);
}

// Contents that differ per file and in length, so a file swapped or cut short shows.
std::string contents_of(int k) { return std::string(static_cast<std::size_t>(100 + 37 * k), static_cast<char>('a' + k % 26)) + std::to_string(k); }

TEST(FileWriteQueue, WritesEveryFileWholeWithinItsLimit) {
  const test::TempDir dir;
  // A limit below one file's size: each write waits for the one before (a file larger than the
  // limit still goes alone).
  FileWriteQueue queue(150);
  for (int k = 0; k < 40; ++k) queue.write(dir.file("sub/file_" + std::to_string(k) + ".txt"), contents_of(k), static_cast<std::size_t>(k));
  EXPECT_TRUE(queue.finish().empty());
  std::vector<std::string> expected;
  for (int k = 0; k < 40; ++k) {
    EXPECT_EQ(test::read_text(dir.file("sub/file_" + std::to_string(k) + ".txt")), contents_of(k)) << k;
    expected.push_back("file_" + std::to_string(k) + ".txt");
  }
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(names_in(dir.path() / "sub"), expected);  // no temporary left
  EXPECT_THROW(queue.write(dir.file("late.txt"), "x"), std::logic_error);
}

TEST(FileWriteQueue, ReplacesAFileAndFollowsALinkAsWriteFileAtomicDoes) {
  const test::TempDir dir;
  test::write_text(dir.file("old.txt"), "old contents");
  fs::create_directory(dir.path() / "elsewhere");
  fs::create_symlink(dir.path() / "elsewhere" / "target.txt", dir.path() / "link.txt");
  {
    FileWriteQueue queue;
    queue.write(dir.file("old.txt"), "new");
    queue.write(dir.file("link.txt"), "through the link");
  }  // the destructor waits for both
  EXPECT_EQ(test::read_text(dir.file("old.txt")), "new");
  EXPECT_TRUE(fs::is_symlink(dir.path() / "link.txt"));
  EXPECT_EQ(test::read_text((dir.path() / "elsewhere" / "target.txt").string()), "through the link");
  EXPECT_EQ(names_in(dir.path()), (std::vector<std::string>{"elsewhere", "link.txt", "old.txt"}));
}

TEST(FileWriteQueue, TheFirstFileInAFolderRemovesItsStaleTemporaries) {
  const test::TempDir dir;
  fs::create_directory(dir.path() / "out");
  fs::create_directory(dir.path() / "target");
  // Stale temporaries of other targets than the one written, in the folder written into and in
  // the folder a link there leads to; a recent one may belong to a live writer and stays, and so
  // do files that only look alike.
  make_stale(dir.file("out/.view_0007.bits.pointvis-tmp-0123456789abcdef"));
  make_stale(dir.file("target/.other.txt.pointvis-tmp-fedcba9876543210"));
  test::write_text(dir.file("out/.view_0008.bits.pointvis-tmp-00000000000000aa"), "a live writer's");
  make_stale(dir.file("out/.view_0009.bits.pointvis-tmp-short"));
  make_stale(dir.file("out/notes.pointvis-tmp-0123456789abcdef"));
  fs::create_symlink(dir.path() / "target" / "real.bits", dir.path() / "out" / "linked.bits");
  FileWriteQueue queue;
  queue.write(dir.file("out/view_0000.bits"), "zero");
  queue.write(dir.file("out/linked.bits"), "one");
  EXPECT_TRUE(queue.finish().empty());
  EXPECT_EQ(names_in(dir.path() / "out"),
            (std::vector<std::string>{".view_0008.bits.pointvis-tmp-00000000000000aa", ".view_0009.bits.pointvis-tmp-short",
                                      "linked.bits", "notes.pointvis-tmp-0123456789abcdef", "view_0000.bits"}));
  EXPECT_EQ(names_in(dir.path() / "target"), (std::vector<std::string>{"real.bits"}));
}

TEST(FileWriteQueue, AFailureIsReportedWithItsTagAndRefusesTheWritesAfterIt) {
  const test::TempDir dir;
  fs::create_directories(dir.path() / "out" / "view_0002.bits");  // a folder where a file must go
  // A limit of 1 byte: the write after the failing one waits until that one has failed, so it is
  // refused (the order a producer sees).
  FileWriteQueue queue(1);
  queue.write(dir.file("out/view_0000.bits"), "zero", 0);
  queue.write(dir.file("out/view_0002.bits"), "two", 2);
  try {
    queue.write(dir.file("out/view_0003.bits"), "three", 3);
    FAIL() << "a write after a failed one was queued";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::write_failed);
    const std::string what = e.what();
    EXPECT_NE(what.find("view_0003.bits"), std::string::npos) << what;
    EXPECT_NE(what.find("an earlier file failed"), std::string::npos) << what;
    EXPECT_NE(what.find("view_0002.bits"), std::string::npos) << what;
  }
  const std::vector<FileWriteQueue::Failure> failures = queue.finish();
  ASSERT_EQ(failures.size(), 1u);
  EXPECT_EQ(failures[0].tag, 2u);
  EXPECT_EQ(failures[0].path, dir.file("out/view_0002.bits"));
  EXPECT_NE(failures[0].message.find("view_0002.bits"), std::string::npos) << failures[0].message;
  ASSERT_TRUE(failures[0].error);
  try {
    std::rethrow_exception(failures[0].error);
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::write_failed);
    EXPECT_EQ(std::string(e.what()), failures[0].message);
  }
  EXPECT_EQ(test::read_text(dir.file("out/view_0000.bits")), "zero");
  EXPECT_FALSE(fs::exists(dir.file("out/view_0003.bits")));
  EXPECT_EQ(names_in(dir.path() / "out"), (std::vector<std::string>{"view_0000.bits", "view_0002.bits"}));
}

}  // namespace
}  // namespace pointvis
