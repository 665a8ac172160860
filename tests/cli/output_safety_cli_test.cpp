// The CLI never destroys what the user has (issue 10, items 1-4): outputs that are inputs are
// refused before any work, special files are written in place, folders are made, and a location
// that cannot be written is found before the input is even read. Special files and file systems
// are made by the tests (a FIFO in a temporary folder, tmpfs in a private mount namespace).
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <string>

#include "pointvis/io.h"
#include "test_support.h"

namespace pointvis {
namespace {

namespace fs = std::filesystem;
using test::pointvis_cli;
using test::shell_quote;

std::string copy_of_spot(const test::TempDir& dir) {
  const std::string path = dir.file("spot.ply");
  fs::copy_file(test::data_path("spot.ply"), path);
  return path;
}

std::string bytes_of(const std::string& path) { return test::read_text(path); }

// The built binary, run in a folder of someone else's files, loads none of them as its libraries:
// CMake's build tree RUNPATH ends in an empty entry (room for the install's), which the dynamic
// loader reads as the current folder, so a libtbb.so.12 there was loaded (here: a junk one ended
// the run, "file too short", exit 127). Junk under the name of every library the CLI links.
TEST(OutputSafetyCli, NoLibraryIsLoadedFromTheCurrentFolder) {
  const test::TempDir dir;
  for (const char* name : {"libtbb.so.12", "libtinyobjloader.so.2rc10", "libembree3.so.3", "libstb.so.0", "liblzf.so.1",
                           "libmpi_cxx.so.40", "libmpi.so.40", "libstdc++.so.6", "libm.so.6", "libgcc_s.so.1", "libc.so.6"})
    test::write_text(dir.file(name), "not a library");
  std::string log;
  EXPECT_EQ(test::run_command("cd " + shell_quote(dir.path().string()) + " && " + shell_quote(test::cli_path()) + " --version", &log), 0)
      << log;
  EXPECT_NE(log.find("pointvis "), std::string::npos) << log;
}

TEST(OutputSafetyCli, OutputThatIsTheInputIsRefusedAndTheInputKept) {
  const test::TempDir dir;
  const std::string spot = copy_of_spot(dir);
  const std::string before = bytes_of(spot);
  fs::create_hard_link(spot, dir.path() / "alias.ply");
  const std::string q = shell_quote(spot);
  const std::string commands[] = {
      "render " + q + " -o " + q,
      "visible " + q + " --eye 1,1,1 --mask " + q,
      "visible " + q + " --eye 1,1,1 --stats " + q,
      "visible " + q + " --eye 1,1,1 -o " + shell_quote(dir.file("alias.ply")),
      "normals " + q + " -o " + shell_quote(dir.file("./spot.ply")),
  };
  for (const std::string& args : commands) {
    std::string output;
    EXPECT_EQ(pointvis_cli(args, &output), 2) << args << "\n" << output;
    EXPECT_NE(output.find("same file as the input"), std::string::npos) << output;
    EXPECT_EQ(bytes_of(spot), before) << "the input was changed by: " << args;
  }
}

TEST(OutputSafetyCli, TwoOutputsNamingOneFileAreRefusedBeforeWork) {
  const test::TempDir dir;
  const std::string out = dir.file("both.ply");
  std::string output;
  EXPECT_EQ(pointvis_cli("visible " + shell_quote(test::data_path("spot.ply")) + " --eye 1,1,1 -o " +
                             shell_quote(out) + " --mask " + shell_quote(dir.file("./both.ply")),
                         &output),
            2)
      << output;
  EXPECT_NE(output.find("name the same file"), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(out));
}

TEST(OutputSafetyCli, FifoOutputIsWrittenInPlace) {
  // What `--mask /dev/null` meets: a file that is not a regular file must stay what it is.
  const test::TempDir dir;
  const std::string fifo = dir.file("mask.fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string output;
  const std::string command = "cat " + shell_quote(fifo) + " > " + shell_quote(dir.file("received.txt")) + " & " +
                              shell_quote(test::cli_path()) + " visible " +
                              shell_quote(test::data_path("spot.ply")) + " --eye 1,1,1 --mask " +
                              shell_quote(fifo) + "; code=$?; wait; exit $code";
  EXPECT_EQ(test::run_command(command, &output), 0) << output;
  struct stat info {};
  ASSERT_EQ(::lstat(fifo.c_str(), &info), 0);
  EXPECT_TRUE(S_ISFIFO(info.st_mode)) << "the FIFO was replaced";
  // One 0/1 line per vertex of Spot.
  const PointCloud spot = read_point_cloud(test::data_path("spot.ply"));
  const std::string received = bytes_of(dir.file("received.txt"));
  EXPECT_EQ(static_cast<std::size_t>(std::count(received.begin(), received.end(), '\n')), spot.size());
}

TEST(OutputSafetyCli, SymbolicLinkOutputReplacesItsTargetAndStays) {
  const test::TempDir dir;
  test::write_text(dir.file("real_mask.txt"), "old");
  fs::create_symlink("real_mask.txt", dir.path() / "mask.txt");
  std::string output;
  EXPECT_EQ(pointvis_cli("visible " + shell_quote(test::data_path("spot.ply")) + " --eye 1,1,1 --mask " +
                             shell_quote(dir.file("mask.txt")),
                         &output),
            0)
      << output;
  EXPECT_TRUE(fs::is_symlink(dir.path() / "mask.txt"));
  EXPECT_NE(bytes_of(dir.file("real_mask.txt")), "old");
}

TEST(OutputSafetyCli, MissingOutputFoldersAreCreated) {
  // The README's first command writes out/figures in a fresh clone, where out/ does not exist.
  const test::TempDir dir;
  std::string output;
  EXPECT_EQ(pointvis_cli("render " + shell_quote(test::data_path("spot.ply")) + " --size 64x64 -o " +
                             shell_quote(dir.file("a/b/spot.png")) + " --stats " +
                             shell_quote(dir.file("c/stats.json")),
                         &output),
            0)
      << output;
  EXPECT_TRUE(fs::exists(dir.path() / "a" / "b" / "spot.png"));
  EXPECT_TRUE(fs::exists(dir.path() / "c" / "stats.json"));
  EXPECT_EQ(pointvis_cli("figures " + shell_quote(test::data_path("spot.ply")) + " --size 96x96 -o " +
                             shell_quote(dir.file("out/figures")),
                         &output),
            0)
      << output;
  EXPECT_TRUE(fs::exists(dir.path() / "out" / "figures" / "index.html"));
}

TEST(OutputSafetyCli, ReadOnlyDestinationIsFoundBeforeTheInputIsRead) {
  // The input does not exist, yet the error is the output's (exit 4): the destination is checked
  // first, so a long run never fails at its end for a reason known at its start.
  const test::TempDir dir;
  fs::create_directory(dir.path() / "ro");
  const std::string ro = dir.file("ro");
  std::string output;
  const std::string inner = "mount -t tmpfs -o ro,size=1m tmpfs " + shell_quote(ro) + " && " +
                            shell_quote(test::cli_path()) + " visible " + shell_quote(dir.file("missing.ply")) +
                            " --eye 1,1,1 --mask " + shell_quote(ro + "/mask.txt");
  EXPECT_EQ(test::run_command("unshare -m sh -c " + shell_quote(inner), &output), 4) << output;
  EXPECT_NE(output.find("Read-only file system"), std::string::npos) << output;
}

TEST(OutputSafetyCli, FullFileSystemKeepsTheOldOutputAndLeavesNoTemporary) {
  const test::TempDir dir;
  fs::create_directory(dir.path() / "small");
  const std::string small = dir.file("small");
  std::string output;
  const std::string inner = "mount -t tmpfs -o size=64k tmpfs " + shell_quote(small) + " && echo keep > " +
                            shell_quote(small + "/points.ply") + " && " + shell_quote(test::cli_path()) +
                            " sample " + shell_quote(test::data_path("spot.ply")) + " -n 100000 -o " +
                            shell_quote(small + "/points.ply") + "; echo code=$?; cat " +
                            shell_quote(small + "/points.ply") + "; ls -A " + shell_quote(small);
  EXPECT_EQ(test::run_command("unshare -m sh -c " + shell_quote(inner), &output), 0) << output;
  EXPECT_NE(output.find("code=4"), std::string::npos) << output;
  EXPECT_NE(output.find("No space left on device"), std::string::npos) << output;
  // The old file is intact and alone: `cat` printed "keep", `ls -A` listed only points.ply.
  EXPECT_NE(output.find("keep\npoints.ply\n"), std::string::npos) << output;
}

}  // namespace
}  // namespace pointvis
