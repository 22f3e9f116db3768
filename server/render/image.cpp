#include "render/image.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace appell::render {

void checkImageSize(int width, int height, const ImageLimits& limits) {
  const auto check = [](const char* what, int value, int limit) {
    if (value < 1 || value > limit)
      throw std::invalid_argument(std::string("image ") + what + " " + std::to_string(value) +
                                  " is out of range: expected 1.." + std::to_string(limit) + " pixels");
  };
  check("width", width, limits.maxWidth);
  check("height", height, limits.maxHeight);
}

Image::Image(int w, int h, std::uint8_t r, std::uint8_t g, std::uint8_t b, std::uint8_t a) : width(w), height(h) {
  if (w < 1 || h < 1)
    throw std::invalid_argument("image size " + std::to_string(w) + "×" + std::to_string(h) + ": expected at least 1×1 pixels");
  rgba.resize(static_cast<std::size_t>(w) * h * 4);
  for (std::size_t i = 0; i < rgba.size(); i += 4) {
    rgba[i] = r;
    rgba[i + 1] = g;
    rgba[i + 2] = b;
    rgba[i + 3] = a;
  }
}

Image resize(const Image& image, int width, int height) {
  Image out(width, height);
  const double sx = static_cast<double>(image.width) / width, sy = static_cast<double>(image.height) / height;
  for (int y = 0; y < height; ++y) {
    const double y0 = y * sy, y1 = (y + 1) * sy;
    for (int x = 0; x < width; ++x) {
      const double x0 = x * sx, x1 = (x + 1) * sx;
      double sum[4] = {0, 0, 0, 0}, area = 0;
      for (int iy = static_cast<int>(y0); iy < std::min(image.height, static_cast<int>(std::ceil(y1))); ++iy) {
        const double wy = std::min<double>(iy + 1, y1) - std::max<double>(iy, y0);
        for (int ix = static_cast<int>(x0); ix < std::min(image.width, static_cast<int>(std::ceil(x1))); ++ix) {
          const double w = wy * (std::min<double>(ix + 1, x1) - std::max<double>(ix, x0));
          const std::uint8_t* p = image.pixel(ix, iy);
          for (int c = 0; c < 4; ++c) sum[c] += w * p[c];
          area += w;
        }
      }
      std::uint8_t* q = out.pixel(x, y);
      for (int c = 0; c < 4; ++c) q[c] = static_cast<std::uint8_t>(std::clamp(std::lround(sum[c] / area), 0L, 255L));
    }
  }
  return out;
}

void blit(const Image& source, Image& target, int x, int y) {
  for (int sy = std::max(0, -y); sy < source.height && y + sy < target.height; ++sy)
    for (int sx = std::max(0, -x); sx < source.width && x + sx < target.width; ++sx)
      std::copy_n(source.pixel(sx, sy), 4, target.pixel(x + sx, y + sy));
}

void fillRect(Image& image, int x, int y, int w, int h, std::uint8_t r, std::uint8_t g, std::uint8_t b, std::uint8_t a) {
  for (int py = std::max(0, y); py < std::min(image.height, y + h); ++py)
    for (int px = std::max(0, x); px < std::min(image.width, x + w); ++px) {
      std::uint8_t* p = image.pixel(px, py);
      p[0] = r, p[1] = g, p[2] = b, p[3] = a;
    }
}

}  // namespace appell::render
