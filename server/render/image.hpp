// An RGBA8 image in memory, rows top-down — what the renderer returns and png.hpp encodes.
#pragma once

#include <cstdint>
#include <vector>

namespace appell::render {

// The sizes an image may have: width and height each in [1, maxWidth] / [1, maxHeight] pixels.
struct ImageLimits {
  int maxWidth = 4096;   // px
  int maxHeight = 4096;  // px
};

// Throws std::invalid_argument naming the width or height that is out of [1, limit], e.g.
// "image width 0 is out of range: expected 1..4096 pixels".
void checkImageSize(int width, int height, const ImageLimits& limits = {});

struct Image {
  int width = 0;                    // px
  int height = 0;                   // px
  std::vector<std::uint8_t> rgba;   // width × height × 4 bytes, row 0 at the top, straight (not premultiplied) alpha

  Image() = default;
  // An image of one colour; throws std::invalid_argument unless width, height >= 1.
  Image(int width, int height, std::uint8_t r = 0, std::uint8_t g = 0, std::uint8_t b = 0, std::uint8_t a = 255);

  std::uint8_t* pixel(int x, int y) { return rgba.data() + 4 * (static_cast<std::size_t>(y) * width + x); }
  const std::uint8_t* pixel(int x, int y) const { return rgba.data() + 4 * (static_cast<std::size_t>(y) * width + x); }
  bool operator==(const Image&) const = default;
};

// The image scaled to width × height by area averaging (each output pixel is the mean of the
// input area it covers); for thumbnails.
Image resize(const Image& image, int width, int height);

// Copies `source` into `target` with its top-left corner at (x, y), clipped to the target.
void blit(const Image& source, Image& target, int x, int y);

// Fills the rectangle [x, x + w) × [y, y + h), clipped to the image.
void fillRect(Image& image, int x, int y, int w, int h, std::uint8_t r, std::uint8_t g, std::uint8_t b, std::uint8_t a = 255);

}  // namespace appell::render
