#include "render/png.hpp"

#include <png.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace appell::render {
namespace {

// png_image (libpng's simplified API, no setjmp in our code) released on every path.
struct PngImage {
  png_image image;
  PngImage() {
    std::memset(&image, 0, sizeof image);
    image.version = PNG_IMAGE_VERSION;
  }
  ~PngImage() { png_image_free(&image); }
  std::string message() const { return image.message[0] != '\0' ? image.message : "unknown libpng error"; }
};

}  // namespace

std::string encodePng(const Image& source, PngChannels channels, const ImageLimits& limits, PngCompression compression) {
  checkImageSize(source.width, source.height, limits);
  if (source.rgba.size() != static_cast<std::size_t>(source.width) * source.height * 4)
    throw std::invalid_argument("image of " + std::to_string(source.width) + "×" + std::to_string(source.height) +
                                " pixels holds " + std::to_string(source.rgba.size()) + " bytes, expected width × height × 4");
  std::vector<std::uint8_t> rgb;
  const void* pixels = source.rgba.data();
  if (channels == PngChannels::kRgb) {
    rgb.resize(static_cast<std::size_t>(source.width) * source.height * 3);
    for (std::size_t i = 0, j = 0; i < source.rgba.size(); i += 4, j += 3) std::memcpy(&rgb[j], &source.rgba[i], 3);
    pixels = rgb.data();
  }
  PngImage png;
  png.image.width = static_cast<png_uint_32>(source.width);
  png.image.height = static_cast<png_uint_32>(source.height);
  png.image.format = channels == PngChannels::kRgba ? PNG_FORMAT_RGBA : PNG_FORMAT_RGB;
  png.image.flags = compression == PngCompression::kFast ? PNG_IMAGE_FLAG_FAST : 0;
  png_alloc_size_t size = 0;
  if (!png_image_write_to_memory(&png.image, nullptr, &size, 0, pixels, 0, nullptr))
    throw std::runtime_error("PNG encoding failed: " + png.message());
  std::string bytes(size, '\0');
  if (!png_image_write_to_memory(&png.image, bytes.data(), &size, 0, pixels, 0, nullptr))
    throw std::runtime_error("PNG encoding failed: " + png.message());
  bytes.resize(size);
  return bytes;
}

void writePng(const std::string& path, const Image& image, PngChannels channels, const ImageLimits& limits,
              PngCompression compression) {
  const std::string bytes = encodePng(image, channels, limits, compression);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error("cannot write \"" + path + "\": " + std::strerror(errno));
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw std::runtime_error("cannot write \"" + path + "\": " + std::strerror(errno));
}

Image decodePng(const std::string& bytes, const ImageLimits& limits) {
  PngImage png;
  if (!png_image_begin_read_from_memory(&png.image, bytes.data(), bytes.size()))
    throw std::runtime_error("not a readable PNG: " + png.message());
  checkImageSize(static_cast<int>(std::min<png_uint_32>(png.image.width, 1u << 30)),
                 static_cast<int>(std::min<png_uint_32>(png.image.height, 1u << 30)), limits);
  png.image.format = PNG_FORMAT_RGBA;
  Image out(static_cast<int>(png.image.width), static_cast<int>(png.image.height));
  if (!png_image_finish_read(&png.image, nullptr, out.rgba.data(), 0, nullptr))
    throw std::runtime_error("not a readable PNG: " + png.message());
  return out;
}

Image readPng(const std::string& path, const ImageLimits& limits) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read \"" + path + "\": " + std::strerror(errno));
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  try {
    return decodePng(bytes, limits);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("\"" + path + "\": " + e.what());
  }
}

}  // namespace appell::render
