// libFuzzer target for the COLMAP text reader (STYLE.md habit 6): any bytes must either parse or
// throw pointvis::Error; anything else (a crash, a sanitizer report, another exception, a huge
// allocation) is a bug. The input is cameras.txt, a 0xFF byte, then images.txt (no 0xFF: all of
// it is cameras.txt and images.txt is empty); 0xFF never occurs in UTF-8 text, so the split takes
// nothing a real file could hold. parse_colmap_text is the parser read_colmap_text runs on the two
// files, so no temporary files are needed.
// Run: pointvis_colmap_fuzz -max_len=4096 -dict=../fuzz/colmap.dict ../tests/corpus/colmap_fuzz
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <set>
#include <string_view>

#include "fuzz_checks.h"
#include "pointvis/camera.h"
#include "pointvis/colmap.h"
#include "pointvis/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const std::size_t separator = input.find('\xff');
  const std::string_view cameras = input.substr(0, separator);
  const std::string_view images = separator == std::string_view::npos ? std::string_view() : input.substr(separator + 1);
  try {
    const pointvis::ColmapModel model = pointvis::parse_colmap_text(cameras, images, "<cameras.txt>", "<images.txt>");
    // What was accepted must hold together: unique image ids, names and models given, and every
    // camera one the rest of the library accepts (colmap.h: "passes validate_camera").
    std::set<int> ids;
    for (const pointvis::ColmapImage& image : model.images) {
      if (!ids.insert(image.image_id).second) __builtin_trap();
      if (image.name.empty() || image.model.empty()) __builtin_trap();
      constexpr std::string_view kBlanks = " \t\r\f\v";  // the reader's blanks: NAME is trimmed of them
      if (kBlanks.find(image.name.front()) != std::string_view::npos) __builtin_trap();
      if (kBlanks.find(image.name.back()) != std::string_view::npos) __builtin_trap();
      pointvis::fuzz::require_valid_camera(image.camera);
      for (double v : image.camera.world_to_camera)
        if (!std::isfinite(v)) __builtin_trap();
    }
  } catch (const pointvis::Error&) {
  }
  return 0;
}
