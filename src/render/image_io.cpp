// PNG and JPEG output and image input through stb. Debian's libstb.so already holds the stb_image and
// stb_image_write implementations, so only the declarations are included here (defining
// STB_*_IMPLEMENTATION as well would duplicate those symbols).
#include <stb_image.h>
#include <stb_image_write.h>

#include <cctype>
#include <climits>
#include <cstddef>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/render.h"

namespace pointvis {
namespace {

// stb_image_write hands the encoded file over in pieces.
void append_to_buffer(void* context, void* data, int size) {
  static_cast<std::string*>(context)->append(static_cast<const char*>(data), static_cast<std::size_t>(size));
}

struct StbImageFree {
  void operator()(unsigned char* pixels) const { stbi_image_free(pixels); }
};


void check_image_to_write(const std::string& path, const Image& image) {
  if (image.width < 1 || image.height < 1)
    throw_bad_argument("writing " + path + ": image is " + std::to_string(image.width) + "x" +
                       std::to_string(image.height) + "; expected at least 1x1 pixels");
  if (image.width > kMaxImageSide || image.height > kMaxImageSide)
    throw_bad_argument("writing " + path + ": image is " + std::to_string(image.width) + "x" +
                       std::to_string(image.height) + "; expected sides of at most " +
                       std::to_string(kMaxImageSide) + " pixels");
  const std::size_t expected = 3 * static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height);
  if (image.rgb.size() != expected)
    throw_bad_argument("writing " + path + ": image holds " + std::to_string(image.rgb.size()) +
                       " bytes; expected " + std::to_string(expected) + " (3 per pixel)");
}

}  // namespace

ImageFormat image_format_for_path(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".png") return ImageFormat::png;
  if (ext == ".jpg" || ext == ".jpeg") return ImageFormat::jpeg;
  throw_bad_argument("'" + path + "': cannot tell the image format from the extension '" + ext +
                     "'; expected .png, .jpg or .jpeg");
}

namespace {

std::string encoded_png(const std::string& path, const Image& image) {
  check_image_to_write(path, image);
  std::string encoded;
  if (stbi_write_png_to_func(append_to_buffer, &encoded, image.width, image.height, 3, image.rgb.data(),
                             3 * image.width) == 0)
    throw_write_failed(path, "PNG encoding failed");
  return encoded;
}

std::string encoded_jpeg(const std::string& path, const Image& image, int quality) {
  check_image_to_write(path, image);
  if (quality < 1 || quality > 100)
    throw_bad_argument("JPEG quality " + std::to_string(quality) + " is out of range; expected 1 to 100");
  std::string encoded;
  if (stbi_write_jpg_to_func(append_to_buffer, &encoded, image.width, image.height, 3, image.rgb.data(), quality) == 0)
    throw_write_failed(path, "JPEG encoding failed");
  return encoded;
}

}  // namespace

void write_png(const std::string& path, const Image& image) { write_file_atomic(path, encoded_png(path, image)); }

void write_jpeg(const std::string& path, const Image& image, int quality) {
  write_file_atomic(path, encoded_jpeg(path, image, quality));
}

std::string encode_image(const std::string& path, const Image& image) {
  return image_format_for_path(path) == ImageFormat::jpeg ? encoded_jpeg(path, image, kDefaultJpegQuality) : encoded_png(path, image);
}

void write_image(const std::string& path, const Image& image) { write_file_atomic(path, encode_image(path, image)); }

Image read_image(const std::string& path) {
  const std::vector<std::byte> bytes = read_file_bytes(path);
  ErrorLocation where;
  where.file = path;
  if (bytes.size() > static_cast<std::size_t>(INT_MAX))
    throw_bad_input(where, "file of " + std::to_string(bytes.size()) + " bytes is too large; expected an image under 2 GiB");
  int width = 0, height = 0, channels_in_file = 0;
  std::unique_ptr<unsigned char, StbImageFree> pixels(
      stbi_load_from_memory(reinterpret_cast<const stbi_uc*>(bytes.data()), static_cast<int>(bytes.size()), &width,
                            &height, &channels_in_file, 3));
  if (!pixels) {
    const char* reason = stbi_failure_reason();
    throw_bad_input(where, std::string("cannot decode image (") + (reason ? reason : "unknown reason") +
                               "); expected a PNG, JPEG, BMP or TGA file");
  }
  if (width < 1 || height < 1 || static_cast<long long>(width) * height > kMaxImagePixels)
    throw_bad_input(where, "image is " + std::to_string(width) + "x" + std::to_string(height) +
                               "; expected at most " + std::to_string(kMaxImagePixels) + " pixels");
  Image image;
  image.width = width;
  image.height = height;
  const std::size_t size = 3 * static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  image.rgb.assign(pixels.get(), pixels.get() + size);
  return image;
}

}  // namespace pointvis
