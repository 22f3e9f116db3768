// PNG through libpng: encode an Image to bytes or a file, decode (for tests and tools).
// Compare decoded pixels, never PNG bytes: encoders may compress the same pixels differently.
#pragma once

#include <string>

#include "render/image.hpp"

namespace appell::render {

enum class PngChannels { kRgba, kRgb };  // kRgb drops alpha
// kFast (libpng's PNG_IMAGE_FLAG_FAST): 3–9× faster, files ~30 % larger — for answers and
// frames; kSmall: the default zlib effort — for files kept in the repository.
enum class PngCompression { kFast, kSmall };

// The PNG file of `image` (8 bits per channel). Throws std::invalid_argument naming the
// width or height when either is outside [1, limits], or when the pixel buffer does not
// hold width × height × 4 bytes; std::runtime_error if libpng fails.
std::string encodePng(const Image& image, PngChannels channels = PngChannels::kRgba, const ImageLimits& limits = {},
                      PngCompression compression = PngCompression::kFast);

// encodePng, written to `path`. Throws std::runtime_error naming the path if it cannot be written.
void writePng(const std::string& path, const Image& image, PngChannels channels = PngChannels::kRgba,
              const ImageLimits& limits = {}, PngCompression compression = PngCompression::kFast);

// Any PNG (grey, palette, RGB, 16-bit, with or without alpha) as RGBA8. Throws
// std::runtime_error for bytes that are not a PNG, std::invalid_argument for an image
// larger than `limits`.
Image decodePng(const std::string& bytes, const ImageLimits& limits = {});
// decodePng of a file; std::runtime_error naming the path if it cannot be read.
Image readPng(const std::string& path, const ImageLimits& limits = {});

}  // namespace appell::render
