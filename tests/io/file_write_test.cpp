// Writes that never destroy (src/io/file_write.cpp): links followed, special files written in
// place, stale temporaries recognised, temporaries removed on a signal. Special files are made by
// the test in its own temporary folder; the system's /dev is never touched.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "io/temporary_files.h"
#include "pointvis/error.h"
#include "pointvis/files.h"
#include "test_support.h"

namespace pointvis {
namespace {

namespace fs = std::filesystem;

using test::names_in;

void set_mtime_seconds_ago(const std::string& path, int seconds) {
  struct timeval times[2];
  gettimeofday(&times[0], nullptr);
  times[0].tv_sec -= seconds;
  times[1] = times[0];
  ASSERT_EQ(::utimes(path.c_str(), times), 0);
}

TEST(FileWrite, SymbolicLinkIsFollowedAndKept) {
  const test::TempDir dir;
  test::write_text(dir.file("target.txt"), "old");
  fs::create_symlink("target.txt", dir.path() / "link.txt");
  write_file_atomic(dir.file("link.txt"), std::string("new contents"));
  EXPECT_TRUE(fs::is_symlink(dir.path() / "link.txt"));
  EXPECT_EQ(fs::read_symlink(dir.path() / "link.txt"), "target.txt");
  EXPECT_EQ(test::read_text(dir.file("target.txt")), "new contents");
  EXPECT_EQ(names_in(dir.path()), (std::vector<std::string>{"link.txt", "target.txt"}));
}

TEST(FileWrite, ChainOfLinksAndDanglingLinkReachTheFinalTarget) {
  const test::TempDir dir;
  fs::create_directory(dir.path() / "real");
  fs::create_symlink("real/new.txt", dir.path() / "b");  // dangling until written
  fs::create_symlink(dir.path() / "b", dir.path() / "a");  // absolute, to a relative link
  write_file_atomic(dir.file("a"), std::string("through two links"));
  EXPECT_TRUE(fs::is_symlink(dir.path() / "a"));
  EXPECT_TRUE(fs::is_symlink(dir.path() / "b"));
  EXPECT_EQ(test::read_text((dir.path() / "real" / "new.txt").string()), "through two links");
}

TEST(FileWrite, LinkLoopIsAnErrorNamingThePath) {
  const test::TempDir dir;
  fs::create_symlink("y", dir.path() / "x");
  fs::create_symlink("x", dir.path() / "y");
  try {
    write_file_atomic(dir.file("x"), std::string("loop"));
    FAIL() << "a link loop was written through";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::write_failed);
    EXPECT_NE(std::string(e.what()).find(dir.file("x")), std::string::npos) << e.what();
  }
}

TEST(FileWrite, FifoIsWrittenInPlaceNotReplaced) {
  const test::TempDir dir;
  const std::string fifo = dir.file("pipe");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string received;
  std::thread reader([&] {
    const int fd = ::open(fifo.c_str(), O_RDONLY);
    char buffer[4096];
    for (ssize_t got; (got = ::read(fd, buffer, sizeof buffer)) > 0;) received.append(buffer, static_cast<std::size_t>(got));
    ::close(fd);
  });
  write_file_atomic(fifo, std::string("through the pipe\n"));
  reader.join();
  EXPECT_EQ(received, "through the pipe\n");
  struct stat info {};
  ASSERT_EQ(::lstat(fifo.c_str(), &info), 0);
  EXPECT_TRUE(S_ISFIFO(info.st_mode)) << "the FIFO was replaced by another kind of file";
  EXPECT_EQ(names_in(dir.path()), std::vector<std::string>{"pipe"});
}

TEST(FileWrite, CharacterDeviceIsWrittenInPlaceNotReplaced) {
  // A private null device (major 1, minor 3) made in the test's own folder: what `--mask
  // /dev/null` meets, without touching the system's /dev.
  const test::TempDir dir;
  const std::string device = dir.file("null");
  if (::mknod(device.c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0) {
    ASSERT_EQ(errno, EPERM) << "mknod failed for another reason than permission";
    GTEST_SKIP() << "creating a device node needs root (CAP_MKNOD); FifoIsWrittenInPlaceNotReplaced covers the "
                    "same in-place path for every user";
  }
  write_file_atomic(device, std::string(100000, 'x'));
  struct stat info {};
  ASSERT_EQ(::lstat(device.c_str(), &info), 0);
  EXPECT_TRUE(S_ISCHR(info.st_mode)) << "the device was replaced by a regular file";
  EXPECT_EQ(names_in(dir.path()), std::vector<std::string>{"null"});
}

TEST(FileWrite, MissingParentFoldersAreCreated) {
  const test::TempDir dir;
  write_file_atomic(dir.file("a/b/c/out.txt"), std::string("deep"));
  EXPECT_EQ(test::read_text(dir.file("a/b/c/out.txt")), "deep");
}

TEST(FileWrite, ReplacedFileKeepsItsPermissionBits) {
  const test::TempDir dir;
  const std::string path = dir.file("script.sh");
  test::write_text(path, "old");
  fs::permissions(path, fs::perms::owner_all | fs::perms::group_read);
  write_file_atomic(path, std::string("new"));
  EXPECT_EQ(fs::status(path).permissions() & fs::perms::all, fs::perms::owner_all | fs::perms::group_read);
}

TEST(FileWrite, StaleTemporaryIsRemovedAndOneInUseIsKept) {
  const test::TempDir dir;
  const std::string stale = dir.file(".out.ply.pointvis-tmp-0123456789abcdef");
  const std::string in_use = dir.file(".out.ply.pointvis-tmp-fedcba9876543210");
  const std::string unrelated = dir.file(".other.ply.pointvis-tmp-0123456789abcdef");
  for (const std::string* p : {&stale, &in_use, &unrelated}) {
    test::write_text(*p, "left by a killed run");
    set_mtime_seconds_ago(*p, 600);
  }
  // A live writer holds its temporary locked; here that writer is this test.
  const int held = ::open(in_use.c_str(), O_RDONLY);
  ASSERT_GE(held, 0);
  ASSERT_EQ(::flock(held, LOCK_EX), 0);
  write_file_atomic(dir.file("out.ply"), std::string("fresh"));
  ::close(held);
  EXPECT_FALSE(fs::exists(stale)) << "the stale temporary of out.ply was left";
  EXPECT_TRUE(fs::exists(in_use)) << "a temporary in use by a live writer was removed";
  EXPECT_TRUE(fs::exists(unrelated)) << "another file's temporary was removed";
  EXPECT_EQ(test::read_text(dir.file("out.ply")), "fresh");
}

TEST(FileWrite, SignalRemovesTheTemporariesInFlight) {
  const test::TempDir dir;
  const std::string temp = dir.file(".big.ply.pointvis-tmp-00000000000000aa");
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The child: a write in progress, stopped mid-way, as an interrupted command is.
    remove_temporary_files_on_signals();
    test::write_text(temp, std::string(1 << 20, 'p'));
    RegisteredTemporary registered(temp);
    const char byte = 1;
    if (::write(ready[1], &byte, 1) != 1) ::_exit(3);
    for (;;) ::pause();
  }
  ::close(ready[1]);
  char byte = 0;
  ASSERT_EQ(::read(ready[0], &byte, 1), 1);
  ::close(ready[0]);
  ASSERT_TRUE(fs::exists(temp));
  ASSERT_EQ(::kill(child, SIGTERM), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM) << "status " << status;
  EXPECT_FALSE(fs::exists(temp)) << "the interrupted write left its temporary";
}

TEST(FileWrite, RemoveNowRemovesOnlyListedTemporaries) {
  const test::TempDir dir;
  test::write_text(dir.file("listed"), "x");
  test::write_text(dir.file("kept"), "y");
  {
    RegisteredTemporary registered(dir.file("listed"));
    remove_temporary_files_now();
  }
  remove_temporary_files_now();  // nothing listed any more
  EXPECT_EQ(names_in(dir.path()), std::vector<std::string>{"kept"});
}

TEST(FileWrite, StandardOutputIsDash) {
  // The child's stdout is a pipe read back here.
  int out[2];
  ASSERT_EQ(::pipe(out), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::dup2(out[1], STDOUT_FILENO);
    ::close(out[0]);
    try {
      write_file_atomic("-", std::string("to stdout\n"));
    } catch (...) {
      ::_exit(2);
    }
    ::_exit(0);
  }
  ::close(out[1]);
  std::string got;
  char buffer[256];
  for (ssize_t n; (n = ::read(out[0], buffer, sizeof buffer)) > 0;) got.append(buffer, static_cast<std::size_t>(n));
  ::close(out[0]);
  int status = 0;
  ::waitpid(child, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  EXPECT_EQ(got, "to stdout\n");
  EXPECT_FALSE(fs::exists("-"));
}

}  // namespace
}  // namespace pointvis
