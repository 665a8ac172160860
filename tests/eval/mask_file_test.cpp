// Mask files: the exchange format with external operators.
#include "pointvis/eval.h"

#include <gtest/gtest.h>

#include "pointvis/error.h"
#include "test_support.h"

namespace pointvis {
namespace {

TEST(EvalMaskFile, RoundTripsAndAcceptsCommonVariants) {
  test::TempDir dir;
  const std::vector<std::uint8_t> mask{1, 0, 0, 1, 1};
  write_mask_file(dir.file("m.txt"), mask);
  EXPECT_EQ(test::read_text(dir.file("m.txt")), "1\n0\n0\n1\n1\n");
  EXPECT_EQ(read_mask_file(dir.file("m.txt")), mask);
  test::write_text(dir.file("crlf.txt"), "1\r\n0\r\n 1 \r\n\r\n\n");  // CRLF, spaces, trailing blank lines
  EXPECT_EQ(read_mask_file(dir.file("crlf.txt")), (std::vector<std::uint8_t>{1, 0, 1}));
  test::write_text(dir.file("no_newline.txt"), "0\n1");
  EXPECT_EQ(read_mask_file(dir.file("no_newline.txt")), (std::vector<std::uint8_t>{0, 1}));
}

TEST(EvalMaskFile, BadLinesNameTheLine) {
  test::TempDir dir;
  auto expect_line = [&](const std::string& text, std::int64_t line) {
    test::write_text(dir.file("bad.txt"), text);
    try {
      read_mask_file(dir.file("bad.txt"));
      FAIL() << "expected an error for '" << text << "'";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::bad_input);
      EXPECT_EQ(e.where().line, line) << e.what();
      EXPECT_EQ(e.where().file, dir.file("bad.txt"));
    }
  };
  expect_line("1\n0\n2\n", 3);
  expect_line("1\n0.5\n", 2);
  expect_line("1\n\n0\n", 2);  // a blank line inside the mask would shift every later point
  expect_line("true\n", 1);
  EXPECT_THROW(read_mask_file(dir.file("missing.txt")), Error);
}

TEST(PackMaskBits, LeastSignificantBitFirst) {
  EXPECT_EQ(pack_mask_bits(std::vector<std::uint8_t>{}), "");
  const std::vector<std::uint8_t> mask{1, 0, 0, 0, 0, 0, 0, 1, 0, 1};
  EXPECT_EQ(pack_mask_bits(mask), std::string("\x81\x02", 2));
}

}  // namespace
}  // namespace pointvis
