// Text on 8-bit images, for labels (the contact sheet of `v4d demo`): glyphs rasterised by
// FreeType from a TrueType/OpenType font file, anti-aliased and blended over the image.
#ifndef V4D_IMAGE_TEXT_H_
#define V4D_IMAGE_TEXT_H_

#include <array>
#include <cstdint>
#include <filesystem>
#include <string_view>

#include "v4d/image.h"
#include "v4d/status.h"

namespace v4d {

// The font labels are drawn in: $V4D_FONT when set, else DejaVu Sans at its Debian path
// (fonts-dejavu-core). The file need not exist: the functions below then return kNotFound.
std::filesystem::path default_label_font();

// Width and height in pixels of `text` (UTF-8) set in `font` at a line height of `pixel_height`
// pixels (1..256). kNotFound when the font file is missing, kInvalidArgument when FreeType cannot
// read it.
Result<std::array<uint32_t, 2>> measure_text(std::string_view text, uint32_t pixel_height,
                                             const std::filesystem::path& font = default_label_font());

// Draws `text` (UTF-8; a byte that is not valid UTF-8 draws as U+FFFD) with the top left of its
// line at (x, y), clipped to the image: each pixel becomes colour·a + pixel·(1 − a), a = the
// glyph's coverage × colour[3] / 255. Errors as measure_text's; on error the image is unchanged.
Status draw_text(ImageRgba8& image, int32_t x, int32_t y, std::string_view text, uint32_t pixel_height,
                 std::array<uint8_t, 4> colour = {255, 255, 255, 255},
                 const std::filesystem::path& font = default_label_font());

}  // namespace v4d

#endif  // V4D_IMAGE_TEXT_H_
