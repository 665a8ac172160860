// Inputs the CLI must answer without misaligning or exhausting anything (issue 10, items 6 and 9):
// a scan with NaN points and no normals keeps one mask line per point; an endless input ends in an
// input error naming it. The endless input is the test's own FIFO, never the system's /dev.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <string>

#include "test_support.h"

namespace pointvis {
namespace {

using test::pointvis_cli;
using test::shell_quote;

TEST(UnusableInputCli, NanPointsWithoutNormalsKeepTheirMaskLine) {
  const test::TempDir dir;
  const std::string pcd = dir.file("frame.pcd");
  // A 3 x 3 organised frame with two pixels without a measurement (NaN), and no normals: the
  // normals are estimated, which must leave the NaN points out rather than fail.
  std::string text =
      "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 3\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 9\nDATA ascii\n";
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i)
      text += (j * 3 + i == 1 || j * 3 + i == 7) ? "nan nan nan\n" : std::to_string(i) + " " + std::to_string(j) + " 0\n";
  test::write_text(pcd, text);
  std::string output;
  ASSERT_EQ(pointvis_cli("visible " + shell_quote(pcd) + " --eye 1,1,5 --target 1,1,0 --mask " +
                             shell_quote(dir.file("mask.txt")) + " --stats " + shell_quote(dir.file("stats.json")),
                         &output),
            0)
      << output;
  // The stats count them.
  EXPECT_NE(test::read_text(dir.file("stats.json")).find("\"invalid_points\": 2"), std::string::npos)
      << test::read_text(dir.file("stats.json"));
  const std::string mask = test::read_text(dir.file("mask.txt"));
  ASSERT_EQ(std::count(mask.begin(), mask.end(), '\n'), 9) << mask;
  EXPECT_EQ(mask.substr(2, 2), "0\n") << "point 1 is NaN: invisible\n" << mask;
  EXPECT_EQ(mask.substr(14, 2), "0\n") << "point 7 is NaN: invisible\n" << mask;
  EXPECT_EQ(std::count(mask.begin(), mask.end(), '1'), 7) << "the 7 measured points face the camera\n" << mask;
  // `normals` keeps every slot too.
  ASSERT_EQ(pointvis_cli("normals " + shell_quote(pcd) + " -o " + shell_quote(dir.file("n.ply")), &output), 0)
      << output;
  EXPECT_NE(output.find("2 points"), std::string::npos) << "the summary counts the unusable points\n" << output;
}

// The limit under test comes from the address space the process may use (ulimit -v). AddressSanitizer
// reserves terabytes of shadow address space at start, so a sanitized CLI cannot run under such a
// limit at all; that build leaves this test out (the read limit itself is tested with an explicit
// size in FileIo, which every build runs).
#if defined(__SANITIZE_ADDRESS__)
#define POINTVIS_TEST_ADDRESS_SANITIZER 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define POINTVIS_TEST_ADDRESS_SANITIZER 1
#endif
#endif
#ifndef POINTVIS_TEST_ADDRESS_SANITIZER
TEST(UnusableInputCli, EndlessInputBehindAPlyNameIsAnInputError) {
  const test::TempDir dir;
  const std::string fifo = dir.file("zero.ply");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // The process may use 1 GiB of address space, so the reader stops after at most a third of it.
  // The writer's own output goes to /dev/null before it blocks opening the FIFO: were it still the
  // test's pipe, a CLI that never opens the FIFO would leave the test waiting for ever instead of
  // failing. It is killed once the CLI has answered.
  std::string output;
  const int code = test::run_command("( yes > " + shell_quote(fifo) + " ) >/dev/null 2>&1 & writer=$!; " +
                                         "ulimit -v 1048576; " + shell_quote(test::cli_path()) + " visible " +
                                         shell_quote(fifo) + " --eye 1,1,1 --mask " +
                                         shell_quote(dir.file("m.txt")) + " 2>&1; code=$?; kill $writer 2>/dev/null; " +
                                         "exit $code",
                                     &output);
  EXPECT_EQ(code, 3) << output;
  EXPECT_NE(output.find(fifo), std::string::npos) << output;
  EXPECT_NE(output.find("without reaching the end"), std::string::npos) << output;
}
#endif

}  // namespace
}  // namespace pointvis
