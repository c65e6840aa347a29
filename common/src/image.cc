#include "v4d/image.h"

#include <algorithm>
#include <cmath>

namespace v4d {

ImageRgba8 to_rgba8(const ImageRgbaF& image) {
  ImageRgba8 out(image.width, image.height);
  for (size_t i = 0; i < image.pixels.size(); ++i) {
    float v = image.pixels[i];
    v = std::isnan(v) ? 0.0f : (v < 0.0f ? 0.0f : (v > 1.0f ? 1.0f : v));
    // std::lround of v·255 (≥ 0): in double, x + 0.5 is exact, and truncation is its floor. Not
    // a libm call per channel (std::lround is one in the baseline x86-64 build).
    out.pixels[i] = static_cast<uint8_t>(static_cast<int>(double(v * 255.0f) + 0.5));
  }
  return out;
}

ImageRgbaF to_rgba_float(const ImageRgba8& image) {
  ImageRgbaF out(image.width, image.height);
  for (size_t i = 0; i < image.pixels.size(); ++i) out.pixels[i] = image.pixels[i] / 255.0f;
  return out;
}

ImageRgba8 contact_sheet(const std::vector<ImageRgba8>& tiles, uint32_t columns, uint32_t gap,
                         std::array<uint8_t, 4> background) {
  const size_t n = tiles.size();
  if (n == 0) return {};
  if (columns == 0) {
    // Integer ceil(sqrt(n)): no rounding surprises at perfect squares.
    columns = 1;
    while (size_t{columns} * columns < n) ++columns;
  }
  const uint32_t rows = static_cast<uint32_t>((n + columns - 1) / columns);
  uint32_t cell_w = 0, cell_h = 0;
  for (const ImageRgba8& t : tiles) {
    cell_w = std::max(cell_w, t.width);
    cell_h = std::max(cell_h, t.height);
  }
  ImageRgba8 sheet(columns * cell_w + (columns + 1) * gap, rows * cell_h + (rows + 1) * gap);
  for (size_t p = 0; p < sheet.pixels.size(); p += 4) {
    std::copy(background.begin(), background.end(), sheet.pixels.begin() + p);
  }
  for (size_t i = 0; i < n; ++i) {
    const ImageRgba8& t = tiles[i];
    if (t.width == 0) continue;  // nothing to copy, and at() of an empty image is out of range
    const uint32_t col = static_cast<uint32_t>(i % columns);
    const uint32_t row = static_cast<uint32_t>(i / columns);
    const uint32_t x0 = gap + col * (cell_w + gap) + (cell_w - t.width) / 2;
    const uint32_t y0 = gap + row * (cell_h + gap) + (cell_h - t.height) / 2;
    for (uint32_t y = 0; y < t.height; ++y) {
      const uint8_t* src = t.at(0, y);
      std::copy(src, src + size_t{4} * t.width, sheet.at(x0, y0 + y));
    }
  }
  return sheet;
}

}  // namespace v4d
