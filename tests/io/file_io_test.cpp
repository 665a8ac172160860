// Whole-file reads and atomic writes (src/io/file_io.cpp).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "test_support.h"

namespace pointvis {
namespace {

namespace fs = std::filesystem;

using test::names_in;

using test::expect_error;

TEST(FileIo, BytesRoundTripExactly) {
  const test::TempDir dir;
  std::vector<std::byte> bytes;
  for (int repeat = 0; repeat < 300; ++repeat)  // every byte value, and more than one read chunk
    for (int v = 0; v < 256; ++v) bytes.push_back(static_cast<std::byte>(v));
  const std::string path = dir.file("bytes.bin");
  write_file_atomic(path, bytes);
  EXPECT_EQ(read_file_bytes(path), bytes);
  EXPECT_EQ(names_in(dir.path()), std::vector<std::string>{"bytes.bin"});
}

TEST(FileIo, TextOverloadAndEmptyFiles) {
  const test::TempDir dir;
  write_file_atomic(dir.file("t.txt"), std::string("line one\nline two\n"));
  EXPECT_EQ(test::read_text(dir.file("t.txt")), "line one\nline two\n");
  write_file_atomic(dir.file("empty"), std::string());
  EXPECT_TRUE(read_file_bytes(dir.file("empty")).empty());
}

TEST(FileIo, ReplacesAnExistingFileAndLeavesNoTemporary) {
  const test::TempDir dir;
  const std::string path = dir.file("target.txt");
  test::write_text(path, "old contents that are longer than the new ones");
  write_file_atomic(path, std::string("new"));
  EXPECT_EQ(test::read_text(path), "new");
  EXPECT_EQ(names_in(dir.path()), std::vector<std::string>{"target.txt"});
}

TEST(FileIo, MissingFileIsBadInputNamingPathAndReason) {
  const test::TempDir dir;
  const std::string path = dir.file("does-not-exist.ply");
  const Error e = expect_error(ErrorKind::bad_input, [&] { read_file_bytes(path); });
  EXPECT_EQ(e.where().file, path);
  const std::string what = e.what();
  EXPECT_NE(what.find(path), std::string::npos) << what;
  EXPECT_NE(what.find("No such file or directory"), std::string::npos) << what;
}

TEST(FileIo, DirectoryIsBadInput) {
  const test::TempDir dir;
  const Error e = expect_error(ErrorKind::bad_input, [&] { read_file_bytes(dir.path().string()); });
  EXPECT_NE(std::string(e.what()).find("Is a directory"), std::string::npos) << e.what();
}

TEST(FileIo, WritingOverADirectoryFailsAndLeavesItAsItWas) {
  // (A missing folder is now created, and a read-only or full file system is tested in a private
  // mount namespace: tests/io/output_paths_test.cpp.)
  const test::TempDir dir;
  const fs::path target = dir.path() / "occupied";
  fs::create_directory(target);
  test::write_text((target / "inside").string(), "keep");
  const Error e =
      expect_error(ErrorKind::write_failed, [&] { write_file_atomic(target.string(), std::string("data")); });
  EXPECT_NE(std::string(e.what()).find(target.string()), std::string::npos) << e.what();
  EXPECT_EQ(names_in(dir.path()), std::vector<std::string>{"occupied"});
  EXPECT_EQ(test::read_text((target / "inside").string()), "keep");
}

}  // namespace
}  // namespace pointvis

namespace pointvis {
namespace {

// Issue 10, item 9: `/dev/zero` behind a .ply name grew memory without limit. The endless input
// here is the test's own: `yes` writing into a FIFO in a temporary folder (it ends by SIGPIPE when
// the reader gives up).
TEST(FileIo, EndlessInputIsAnErrorAtTheLimitNotExhaustedMemory) {
  const test::TempDir dir;
  const std::string fifo = dir.file("endless.ply");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // The writer runs in a subshell whose output is /dev/null first: opening the FIFO blocks until this
  // process opens it, and run_command waits for everything that holds its pipe.
  ASSERT_EQ(test::run_command("(yes > " + test::shell_quote(fifo) + ") >/dev/null 2>&1 &"), 0);
  const Error e = test::expect_error(ErrorKind::bad_input, [&] { read_file_bytes(fifo, std::uint64_t{1} << 20); });
  const std::string m = e.what();
  EXPECT_EQ(m.rfind(fifo, 0), 0u) << m;
  EXPECT_NE(m.find("more than 1 MiB without reaching the end"), std::string::npos) << m;
  // A stream that ends within the limit is read whole.
  const std::string short_fifo = dir.file("short.txt");
  ASSERT_EQ(::mkfifo(short_fifo.c_str(), 0600), 0);
  ASSERT_EQ(test::run_command("(printf 'abc' > " + test::shell_quote(short_fifo) + ") >/dev/null 2>&1 &"), 0);
  EXPECT_EQ(read_file_bytes(short_fifo, 1 << 20).size(), 3u);
  // The default limit is a real bound: below the physical memory.
  EXPECT_GT(max_unsized_read_bytes(), 0u);
  EXPECT_LT(max_unsized_read_bytes(), static_cast<std::uint64_t>(::sysconf(_SC_PHYS_PAGES)) *
                                          static_cast<std::uint64_t>(::sysconf(_SC_PAGE_SIZE)));
}

}  // namespace
}  // namespace pointvis
