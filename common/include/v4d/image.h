// In-memory RGBA images: 8-bit (PNG, display, E_A/E_T comparison) and float (OpenEXR, linear
// partial images). Rows top to bottom, pixels left to right, channels R, G, B, A.
#ifndef V4D_IMAGE_H_
#define V4D_IMAGE_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace v4d {

// An RGBA image with channels of type Channel.
template <class Channel>
struct ImageRgba {
  uint32_t width = 0, height = 0;
  std::vector<Channel> pixels;  // 4·width·height
  ImageRgba() = default;
  ImageRgba(uint32_t w, uint32_t h) : width(w), height(h), pixels(size_t{4} * w * h, Channel{0}) {}
  Channel* at(uint32_t x, uint32_t y) { return &pixels[(size_t{y} * width + x) * 4]; }
  const Channel* at(uint32_t x, uint32_t y) const { return &pixels[(size_t{y} * width + x) * 4]; }
  friend bool operator==(const ImageRgba&, const ImageRgba&) = default;
};

using ImageRgba8 = ImageRgba<uint8_t>;  // 0..255 per channel (PNG, comparisons)
using ImageRgbaF = ImageRgba<float>;    // linear, unbounded (OpenEXR, partial images)

// Clamps to [0, 1] and rounds to nearest: v8 = round(255·clamp(v)).
ImageRgba8 to_rgba8(const ImageRgbaF& image);
ImageRgbaF to_rgba_float(const ImageRgba8& image);

// Lays tiles out row by row in a grid, for viewing many renderings side by side (time steps,
// views, decoders). Every cell is the largest tile width × the largest tile height, so tiles of
// different sizes line up; each tile sits centred in its cell (rounded towards the top left).
// rows = ceil(n / columns); `gap` background pixels separate the cells and frame the border.
// columns 0 → ceil(sqrt(n)), a near-square sheet. No tiles → a 0×0 image. The caller keeps the
// tiles; the sheet is a new image. Precondition: the sheet's width and height fit in 32 bits.
ImageRgba8 contact_sheet(const std::vector<ImageRgba8>& tiles, uint32_t columns, uint32_t gap = 4,
                         std::array<uint8_t, 4> background = {32, 32, 32, 255});

}  // namespace v4d

#endif  // V4D_IMAGE_H_
