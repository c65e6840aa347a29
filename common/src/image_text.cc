// Text on images through FreeType: one face opened per call (labels are few), each code point's
// glyph rendered to an 8-bit coverage bitmap and blended at the pen position.
#include "v4d/image_text.h"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <cstdlib>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

namespace v4d {
namespace {

struct LibraryDeleter {
  void operator()(FT_Library library) const { FT_Done_FreeType(library); }
};
struct FaceDeleter {
  void operator()(FT_Face face) const { FT_Done_Face(face); }
};
using LibraryHandle = std::unique_ptr<std::remove_pointer_t<FT_Library>, LibraryDeleter>;
using FaceHandle = std::unique_ptr<std::remove_pointer_t<FT_Face>, FaceDeleter>;

// A face at a pixel size; the library outlives the face (members are destroyed in reverse order).
struct Font {
  LibraryHandle library;
  FaceHandle face;
  int ascender = 0, descender = 0;  // pixels above and below the baseline
};

Result<Font> open_font(const std::filesystem::path& path, uint32_t pixel_height) {
  if (pixel_height < 1 || pixel_height > 256) {
    return Status(ErrorCode::kInvalidArgument, "text: pixel height " + std::to_string(pixel_height) + " is not in 1..256");
  }
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return Status(ErrorCode::kNotFound, "font " + path.string() + " not found (install fonts-dejavu-core or set V4D_FONT)");
  }
  Font font;
  FT_Library library = nullptr;
  if (FT_Init_FreeType(&library) != 0) return Status(ErrorCode::kInternal, "text: FreeType did not initialise");
  font.library.reset(library);
  FT_Face face = nullptr;
  if (FT_New_Face(library, path.c_str(), 0, &face) != 0) {
    return Status(ErrorCode::kInvalidArgument, "font " + path.string() + ": FreeType cannot read it");
  }
  font.face.reset(face);
  if (FT_Set_Pixel_Sizes(face, 0, pixel_height) != 0) {
    return Status(ErrorCode::kInvalidArgument, "font " + path.string() + ": no size of " + std::to_string(pixel_height) + " pixels");
  }
  font.ascender = static_cast<int>((face->size->metrics.ascender + 63) >> 6);
  font.descender = static_cast<int>((-face->size->metrics.descender + 63) >> 6);
  return font;
}

// UTF-8 to code points; a byte that starts no valid sequence becomes U+FFFD.
std::vector<char32_t> code_points(std::string_view text) {
  std::vector<char32_t> out;
  for (size_t i = 0; i < text.size();) {
    const auto b = static_cast<unsigned char>(text[i]);
    const int length = b < 0x80 ? 1 : (b >> 5) == 0x6 ? 2 : (b >> 4) == 0xE ? 3 : (b >> 3) == 0x1E ? 4 : 0;
    char32_t c = length == 1 ? b : length == 2 ? (b & 0x1F) : length == 3 ? (b & 0x0F) : (b & 0x07);
    bool valid = length > 0 && i + length <= text.size();
    for (int k = 1; valid && k < length; ++k) {
      const auto next = static_cast<unsigned char>(text[i + k]);
      valid = (next & 0xC0) == 0x80;
      c = (c << 6) | (next & 0x3F);
    }
    out.push_back(valid ? c : U'\uFFFD');
    i += valid ? length : 1;
  }
  return out;
}

// Walks the glyphs of `text` on a baseline at pen (0, 0), calling fn(bitmap, left, top) for each
// rendered glyph; returns the advance width in pixels.
template <class Fn>
Result<int> lay_out(Font& font, std::string_view text, Fn&& fn) {
  FT_Face face = font.face.get();
  FT_Pos pen = 0;  // 26.6 fixed point
  FT_UInt previous = 0;
  for (char32_t c : code_points(text)) {
    const FT_UInt glyph = FT_Get_Char_Index(face, c);
    if (previous != 0 && glyph != 0 && FT_HAS_KERNING(face)) {
      FT_Vector kerning;
      if (FT_Get_Kerning(face, previous, glyph, FT_KERNING_DEFAULT, &kerning) == 0) pen += kerning.x;
    }
    if (FT_Load_Glyph(face, glyph, FT_LOAD_RENDER) != 0) {
      return Status(ErrorCode::kInvalidArgument, "text: FreeType cannot render U+" + std::to_string(uint32_t(c)));
    }
    const FT_GlyphSlot slot = face->glyph;
    fn(slot->bitmap, static_cast<int>((pen + 32) >> 6) + slot->bitmap_left, slot->bitmap_top);
    pen += slot->advance.x;
    previous = glyph;
  }
  return static_cast<int>((pen + 63) >> 6);
}

}  // namespace

std::filesystem::path default_label_font() {
  if (const char* font = std::getenv("V4D_FONT"); font != nullptr && *font != '\0') return font;
  return "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
}

Result<std::array<uint32_t, 2>> measure_text(std::string_view text, uint32_t pixel_height, const std::filesystem::path& font) {
  V4D_ASSIGN_OR_RETURN(Font f, open_font(font, pixel_height));
  V4D_ASSIGN_OR_RETURN(int width, lay_out(f, text, [](const FT_Bitmap&, int, int) {}));
  return std::array<uint32_t, 2>{static_cast<uint32_t>(std::max(width, 0)), static_cast<uint32_t>(f.ascender + f.descender)};
}

Status draw_text(ImageRgba8& image, int32_t x, int32_t y, std::string_view text, uint32_t pixel_height,
                 std::array<uint8_t, 4> colour, const std::filesystem::path& font) {
  V4D_ASSIGN_OR_RETURN(Font f, open_font(font, pixel_height));
  // Laid out into a copy first, so that an error half way leaves the image as it was.
  ImageRgba8 out = image;
  const int baseline = y + f.ascender;
  auto blit = [&](const FT_Bitmap& bitmap, int left, int top) {
    if (bitmap.pixel_mode != FT_PIXEL_MODE_GRAY) return;  // a bitmap-only font's mono glyphs: none in DejaVu
    for (unsigned row = 0; row < bitmap.rows; ++row) {
      const int py = baseline - top + static_cast<int>(row);
      if (py < 0 || py >= static_cast<int>(out.height)) continue;
      for (unsigned column = 0; column < bitmap.width; ++column) {
        const int px = x + left + static_cast<int>(column);
        if (px < 0 || px >= static_cast<int>(out.width)) continue;
        const unsigned coverage = bitmap.buffer[row * bitmap.pitch + column];
        const unsigned a = (coverage * colour[3] + 127) / 255;  // 0..255
        uint8_t* p = out.at(static_cast<uint32_t>(px), static_cast<uint32_t>(py));
        for (int c = 0; c < 3; ++c) p[c] = static_cast<uint8_t>((colour[c] * a + p[c] * (255 - a) + 127) / 255);
        p[3] = static_cast<uint8_t>(std::max<unsigned>(p[3], a));
      }
    }
  };
  V4D_RETURN_IF_ERROR(lay_out(f, text, blit).status());
  image = std::move(out);
  return Status();
}

}  // namespace v4d
