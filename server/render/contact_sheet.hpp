// Frames tiled into one picture with a label on each (the times of a trajectory), and the
// tiny built-in bitmap font that writes the labels (no font library).
#pragma once

#include <string>
#include <vector>

#include "render/image.hpp"

namespace appell::render {

// The font: 5 × 7 pixel glyphs in 6 × 8 cells, times `scale`. It knows the digits and
// " .,:-+=()/" and the letters "a e f m q r s t" (what "t = 0.406 s" and "frame 12" need);
// any other character is drawn as a hollow box.
inline constexpr int kGlyphWidth = 6, kGlyphHeight = 8;  // px per character at scale 1, spacing included
int textWidth(const std::string& text, int scale = 1);    // px
// Writes `text` with the top-left of its first cell at (x, y), clipped to the image.
void drawText(Image& image, int x, int y, const std::string& text, int scale, std::uint8_t r, std::uint8_t g,
              std::uint8_t b);

// Where N frames of width × height go on a sheet that fits `limits`: ceil(√N) columns, tiles
// scaled down (never up) to fit, 4 px gaps.
struct SheetLayout {
  int columns = 1, rows = 1;
  int tileWidth = 1, tileHeight = 1;  // px
};
inline constexpr int kSheetGap = 4;  // px between tiles and around them
SheetLayout contactSheetLayout(int frames, int width, int height, const ImageLimits& limits = {});

// The frames (all of the same size; thumbnails already at the layout's tile size are copied as they are) in a grid of ceil(√N) columns, row by row, each with its
// label in a box at its top-left corner, scaled down if needed so the sheet fits `limits`.
// Throws std::invalid_argument for no frames, frames of different sizes, or labels.size() != N.
Image contactSheet(const std::vector<Image>& frames, const std::vector<std::string>& labels, const ImageLimits& limits = {});

}  // namespace appell::render
