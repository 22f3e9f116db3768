#include "render/contact_sheet.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>

namespace appell::render {
namespace {

// Rows top to bottom, bit 4 = leftmost pixel.
using Glyph = std::array<std::uint8_t, 7>;

const Glyph* glyph(char c) {
  static const Glyph digits[10] = {
      {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}, {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E},
      {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}, {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E},
      {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}, {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E},
      {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}, {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08},
      {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}, {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}};
  static const Glyph space = {0, 0, 0, 0, 0, 0, 0};
  static const Glyph period = {0, 0, 0, 0, 0, 0x0C, 0x0C};
  static const Glyph comma = {0, 0, 0, 0, 0x0C, 0x04, 0x08};
  static const Glyph colon = {0, 0x0C, 0x0C, 0, 0x0C, 0x0C, 0};
  static const Glyph minus = {0, 0, 0, 0x1F, 0, 0, 0};
  static const Glyph plus = {0, 0x04, 0x04, 0x1F, 0x04, 0x04, 0};
  static const Glyph equals = {0, 0, 0x1F, 0, 0x1F, 0, 0};
  static const Glyph open = {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02};
  static const Glyph close = {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08};
  static const Glyph slash = {0x01, 0x01, 0x02, 0x04, 0x08, 0x10, 0x10};
  static const Glyph a = {0, 0, 0x0E, 0x01, 0x0F, 0x11, 0x0F};
  static const Glyph e = {0, 0, 0x0E, 0x11, 0x1F, 0x10, 0x0E};
  static const Glyph f = {0x06, 0x09, 0x08, 0x1C, 0x08, 0x08, 0x08};
  static const Glyph m = {0, 0, 0x1A, 0x15, 0x15, 0x11, 0x11};
  static const Glyph q = {0, 0, 0x0F, 0x11, 0x0F, 0x01, 0x01};
  static const Glyph r = {0, 0, 0x16, 0x19, 0x10, 0x10, 0x10};
  static const Glyph s = {0, 0, 0x0E, 0x10, 0x0E, 0x01, 0x1E};
  static const Glyph t = {0x08, 0x08, 0x1C, 0x08, 0x08, 0x09, 0x06};
  if (c >= '0' && c <= '9') return &digits[c - '0'];
  switch (c) {
    case ' ': return &space;
    case '.': return &period;
    case ',': return &comma;
    case ':': return &colon;
    case '-': return &minus;
    case '+': return &plus;
    case '=': return &equals;
    case '(': return &open;
    case ')': return &close;
    case '/': return &slash;
    case 'a': return &a;
    case 'e': return &e;
    case 'f': return &f;
    case 'm': return &m;
    case 'q': return &q;
    case 'r': return &r;
    case 's': return &s;
    case 't': return &t;
    default: return nullptr;
  }
}

void setPixel(Image& image, int x, int y, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  if (x < 0 || y < 0 || x >= image.width || y >= image.height) return;
  std::uint8_t* p = image.pixel(x, y);
  p[0] = r, p[1] = g, p[2] = b, p[3] = 255;
}

}  // namespace

int textWidth(const std::string& text, int scale) { return static_cast<int>(text.size()) * kGlyphWidth * scale; }

void drawText(Image& image, int x, int y, const std::string& text, int scale, std::uint8_t r, std::uint8_t g,
              std::uint8_t b) {
  static const Glyph box = {0x1F, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1F};
  for (std::size_t i = 0; i < text.size(); ++i) {
    const Glyph* shape = glyph(text[i]);
    if (shape == nullptr) shape = &box;
    const int left = x + static_cast<int>(i) * kGlyphWidth * scale;
    for (int row = 0; row < 7; ++row)
      for (int col = 0; col < 5; ++col)
        if ((*shape)[row] & (0x10 >> col))
          for (int dy = 0; dy < scale; ++dy)
            for (int dx = 0; dx < scale; ++dx) setPixel(image, left + col * scale + dx, y + row * scale + dy, r, g, b);
  }
}

SheetLayout contactSheetLayout(int n, int width, int height, const ImageLimits& limits) {
  if (n < 1) throw std::invalid_argument("contact sheet: no frames");
  checkImageSize(width, height, limits);
  SheetLayout layout;
  layout.columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
  layout.rows = (n + layout.columns - 1) / layout.columns;
  const double scale =
      std::min({1.0, static_cast<double>(limits.maxWidth - kSheetGap * (layout.columns + 1)) / (layout.columns * width),
                static_cast<double>(limits.maxHeight - kSheetGap * (layout.rows + 1)) / (layout.rows * height)});
  layout.tileWidth = std::max(1, static_cast<int>(std::floor(width * scale)));
  layout.tileHeight = std::max(1, static_cast<int>(std::floor(height * scale)));
  return layout;
}

Image contactSheet(const std::vector<Image>& frames, const std::vector<std::string>& labels, const ImageLimits& limits) {
  if (frames.empty()) throw std::invalid_argument("contact sheet: no frames");
  if (labels.size() != frames.size())
    throw std::invalid_argument("contact sheet: " + std::to_string(frames.size()) + " frames but " +
                                std::to_string(labels.size()) + " labels");
  const int width = frames[0].width, height = frames[0].height;
  for (const Image& f : frames)
    if (f.width != width || f.height != height) throw std::invalid_argument("contact sheet: frames of different sizes");
  const int n = static_cast<int>(frames.size());
  const SheetLayout layout = contactSheetLayout(n, width, height, limits);
  const int columns = layout.columns, rows = layout.rows, tileWidth = layout.tileWidth, tileHeight = layout.tileHeight;
  constexpr int kGap = kSheetGap;
  Image sheet(columns * tileWidth + (columns + 1) * kGap, rows * tileHeight + (rows + 1) * kGap, 60, 63, 68);
  const int textScale = tileWidth >= 320 ? 2 : 1;
  for (int k = 0; k < n; ++k) {
    const int x = kGap + (k % columns) * (tileWidth + kGap), y = kGap + (k / columns) * (tileHeight + kGap);
    blit(tileWidth == width && tileHeight == height ? frames[k] : resize(frames[k], tileWidth, tileHeight), sheet, x, y);
    const int pad = 2 * textScale;
    fillRect(sheet, x, y, textWidth(labels[k], textScale) + 2 * pad - textScale, kGlyphHeight * textScale + 2 * pad - textScale,
             255, 255, 255);
    drawText(sheet, x + pad, y + pad, labels[k], textScale, 20, 22, 26);
  }
  return sheet;
}

}  // namespace appell::render
