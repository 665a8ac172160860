// Outputs checked before any work (src/io/output_paths.cpp): an output that is an input, two
// outputs naming one file, folders made as mkdir -p, and locations that cannot be written.
#include <gtest/gtest.h>
#include <sched.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/files.h"
#include "test_support.h"

namespace pointvis {
namespace {

namespace fs = std::filesystem;

ErrorKind error_kind_of(const std::function<void()>& f, std::string* what = nullptr) {
  try {
    f();
  } catch (const Error& e) {
    if (what) *what = e.what();
    return e.kind();
  }
  ADD_FAILURE() << "expected pointvis::Error, nothing was thrown";
  return ErrorKind::bad_input;
}

std::vector<NamedPath> one(const std::string& path, const std::string& name) { return {{path, name}}; }

TEST(OutputPaths, OutputThatIsTheInputIsRefusedHoweverSpelled) {
  const test::TempDir dir;
  const std::string input = dir.file("cloud.ply");
  test::write_text(input, "not to be destroyed");
  fs::create_hard_link(input, dir.path() / "hard.ply");
  fs::create_symlink("cloud.ply", dir.path() / "soft.ply");
  fs::create_directory(dir.path() / "sub");
  for (const std::string& spelling : {input, dir.file("./cloud.ply"), dir.file("sub/../cloud.ply"),
                                      dir.file("hard.ply"), dir.file("soft.ply")}) {
    std::string what;
    EXPECT_EQ(error_kind_of([&] { prepare_outputs(one(input, "INPUT"), one(spelling, "-o")); }, &what),
              ErrorKind::bad_argument)
        << spelling;
    EXPECT_NE(what.find("same file as the input"), std::string::npos) << what;
    EXPECT_NE(what.find("-o"), std::string::npos) << what;
  }
  EXPECT_EQ(test::read_text(input), "not to be destroyed");
}

TEST(OutputPaths, TwoOutputsNamingOneFileAreRefused) {
  const test::TempDir dir;
  test::write_text(dir.file("existing.txt"), "x");
  const std::vector<std::pair<std::string, std::string>> pairs = {
      {dir.file("existing.txt"), dir.file("./existing.txt")},
      {dir.file("new.txt"), dir.file("sub/../new.txt")},
      {dir.file("new.txt"), dir.file("new.txt")},
  };
  fs::create_directory(dir.path() / "sub");
  for (const auto& [a, b] : pairs) {
    std::string what;
    const std::vector<NamedPath> outputs = {{a, "-o"}, {b, "--mask"}};
    EXPECT_EQ(error_kind_of([&] { prepare_outputs({}, outputs); }, &what), ErrorKind::bad_argument) << a << " " << b;
    EXPECT_NE(what.find("name the same file"), std::string::npos) << what;
  }
  const std::vector<NamedPath> distinct = {{dir.file("a.txt"), "-o"}, {dir.file("b.txt"), "--mask"}};
  EXPECT_NO_THROW(prepare_outputs({}, distinct));
}

TEST(OutputPaths, MissingFoldersAreCreatedForFilesAndFolders) {
  const test::TempDir dir;
  prepare_outputs({}, one(dir.file("a/b/out.png"), "-o"), one(dir.file("c/d/masks"), "--out-dir"));
  EXPECT_TRUE(fs::is_directory(dir.path() / "a" / "b"));
  EXPECT_TRUE(fs::is_directory(dir.path() / "c" / "d" / "masks"));
  EXPECT_FALSE(fs::exists(dir.path() / "a" / "b" / "out.png")) << "the check must not create the output itself";
  // Nothing but the folders: the probe files are gone.
  EXPECT_TRUE(fs::is_empty(dir.path() / "a" / "b"));
  EXPECT_TRUE(fs::is_empty(dir.path() / "c" / "d" / "masks"));
}

TEST(OutputPaths, AFolderWhereAFileIsExpectedAndTheReverseAreRefused) {
  const test::TempDir dir;
  fs::create_directory(dir.path() / "folder");
  test::write_text(dir.file("file"), "x");
  EXPECT_EQ(error_kind_of([&] { prepare_outputs({}, one(dir.file("folder"), "-o")); }), ErrorKind::write_failed);
  EXPECT_EQ(error_kind_of([&] { prepare_outputs({}, {}, one(dir.file("file"), "--out-dir")); }),
            ErrorKind::write_failed);
}

TEST(OutputPaths, StandardOutputMayBeNamedOnce) {
  EXPECT_NO_THROW(prepare_outputs({}, one("-", "--mask")));
  const std::vector<NamedPath> twice = {{"-", "--mask"}, {"-", "--stats"}};
  EXPECT_EQ(error_kind_of([&] { prepare_outputs({}, twice); }), ErrorKind::bad_argument);
}

TEST(OutputPaths, FifoOutputIsAcceptedAsItIs) {
  const test::TempDir dir;
  ASSERT_EQ(::mkfifo(dir.file("pipe").c_str(), 0600), 0);
  EXPECT_NO_THROW(prepare_outputs({}, one(dir.file("pipe"), "--mask")));  // no probe, no blocking open
}

// Runs `body` in a child process with a private mount namespace in which `dir` is a fresh tmpfs
// mounted with `options`; returns the child's exit code (or 100 + the step that failed).
int in_private_tmpfs(const std::string& dir, unsigned long flags, const std::string& options,
                     const std::function<int()>& body) {
  const pid_t child = ::fork();
  if (child == 0) {
    if (::unshare(CLONE_NEWNS) != 0) ::_exit(101);
    if (::mount("none", "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0) ::_exit(102);
    if (::mount("tmpfs", dir.c_str(), "tmpfs", flags, options.c_str()) != 0) ::_exit(103);
    ::_exit(body());
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 200;
}

TEST(OutputPaths, ReadOnlyFileSystemIsFoundBeforeAnyWork) {
  // Root writes into a mode-555 folder, so only a read-only file system makes the check fail for
  // every user: one mounted in the child's own namespace.
  const test::TempDir dir;
  fs::create_directory(dir.path() / "ro");
  const std::string ro = dir.file("ro");
  const int code = in_private_tmpfs(ro, MS_RDONLY, "size=1m", [&] {
    try {
      prepare_outputs({}, one(ro + "/mask.txt", "--mask"));
    } catch (const Error& e) {
      const std::string what = e.what();
      return e.kind() == ErrorKind::write_failed && what.find("Read-only file system") != std::string::npos &&
                     what.find("--mask") != std::string::npos
                 ? 0
                 : 1;
    }
    return 2;
  });
  EXPECT_EQ(code, 0) << "1: wrong error, 2: no error, 10x: the namespace could not be set up";
}

TEST(OutputPaths, FullFileSystemFailsTheWriteAndKeepsTheOldFile) {
  const test::TempDir dir;
  fs::create_directory(dir.path() / "small");
  const std::string small = dir.file("small");
  const int code = in_private_tmpfs(small, 0, "size=64k", [&] {
    const std::string target = small + "/out.bin";
    test::write_text(target, "old contents");
    try {
      write_file_atomic(target, std::string(1 << 20, 'z'));
    } catch (const Error& e) {
      if (e.kind() != ErrorKind::write_failed) return 1;
      if (test::read_text(target) != "old contents") return 3;
      std::size_t entries = 0;
      for (const auto& entry : fs::directory_iterator(small)) entries += entry.is_regular_file() ? 1 : 0;
      return entries == 1 ? 0 : 4;  // no temporary left beside it
    }
    return 2;
  });
  EXPECT_EQ(code, 0) << "1: wrong error, 2: no error, 3: old file damaged, 4: temporary left, 10x: namespace";
}

}  // namespace
}  // namespace pointvis
