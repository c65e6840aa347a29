// A built-in 5×7 pixel font for labelling benchmark plots: no font files, no font library.
// Each glyph sits in a 6×8 cell (one column and one row of spacing), scaled by an integer factor.
// Text is UTF-8: a multi-byte character is one glyph; characters the font lacks draw as a
// look-alike (× as x, ³ as 3) or, failing that, as a small hollow box.
#ifndef V4D_BENCH_PLOT_BITMAP_FONT_H_
#define V4D_BENCH_PLOT_BITMAP_FONT_H_

#include <array>
#include <cstdint>
#include <string>

#include "v4d/image.h"

namespace bench {

inline constexpr int kGlyphCellWidth = 6;   // pixels per character at scale 1, spacing included
inline constexpr int kGlyphCellHeight = 8;  // pixels per line at scale 1, spacing included

// Paints [x, x+w) × [y, y+h) opaque `rgb`, clipped to the image: the one primitive that both the
// glyphs and the plots are drawn with, so nothing ever writes out of bounds.
void fill_rect(v4d::ImageRgba8& image, int64_t x, int64_t y, int64_t w, int64_t h,
               std::array<uint8_t, 3> rgb);

// Draws `utf8` with its top-left corner at (x, y), clipped to the image. scale < 1 counts as 1.
void draw_text(v4d::ImageRgba8& image, int x, int y, const std::string& utf8,
               std::array<uint8_t, 3> rgb, int scale = 1);

// The width draw_text covers: kGlyphCellWidth·scale per character (trailing spacing included).
int text_width(const std::string& utf8, int scale = 1);

}  // namespace bench

#endif  // V4D_BENCH_PLOT_BITMAP_FONT_H_
