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

// Each of the 256 byte values in each of the 8 places of a block: nonzero is 1 whatever its bits
// (the packing tests a whole block's bytes at once).
TEST(PackMaskBits, EveryByteValueInEveryPlaceOfABlock) {
  for (unsigned value = 0; value < 256; ++value)
    for (unsigned place = 0; place < 8; ++place) {
      std::vector<std::uint8_t> mask(16, 0);
      mask[place] = static_cast<std::uint8_t>(value);
      mask[8 + (place + 3) % 8] = static_cast<std::uint8_t>(value);
      for (unsigned k = 0; k < 8; ++k)
        if (k != place) mask[k] = static_cast<std::uint8_t>(k == (place + 5) % 8 ? 0xFF : 0);
      const std::string bits = pack_mask_bits(mask);
      ASSERT_EQ(bits.size(), 2u);
      for (std::size_t i = 0; i < 16; ++i)
        EXPECT_EQ((static_cast<unsigned char>(bits[i / 8]) >> (i % 8)) & 1u, mask[i] != 0 ? 1u : 0u)
            << "value " << value << " place " << place << " entry " << i;
    }
}

// Every length around the 8-point blocks, and nonzero values other than 1 (a mask of counts): the
// text and the bits say 1 for each, and read back as 1.
TEST(PackMaskBits, RoundTripsEveryLengthAndNonzeroValue) {
  test::TempDir dir;
  std::uint32_t state = 12345;
  for (std::size_t n = 0; n <= 24; ++n) {
    std::vector<std::uint8_t> mask(n), ones(n);
    std::string text;
    for (std::size_t i = 0; i < n; ++i) {
      state = state * 1664525u + 1013904223u;
      mask[i] = static_cast<std::uint8_t>((state >> 24) % 3);  // 0, 1 or 2
      ones[i] = mask[i] != 0;
      text += ones[i] ? "1\n" : "0\n";
    }
    const std::string bits = pack_mask_bits(mask);
    ASSERT_EQ(bits.size(), (n + 7) / 8);
    for (std::size_t i = 0; i < n; ++i)
      EXPECT_EQ((static_cast<unsigned char>(bits[i / 8]) >> (i % 8)) & 1u, ones[i]) << "n " << n << " point " << i;
    EXPECT_EQ(unpack_mask_bits(std::as_bytes(std::span(bits.data(), bits.size())), n, "m"), ones);
    write_mask_file(dir.file("m.txt"), mask);
    EXPECT_EQ(test::read_text(dir.file("m.txt")), text);
    EXPECT_EQ(read_mask_file(dir.file("m.txt")), ones);
  }
}

}  // namespace
}  // namespace pointvis
