// In-memory RGBA images: 8-bit (PNG, display, E_A/E_T comparison) and float (OpenEXR, linear
// partial images). Rows top to bottom, pixels left to right, channels R, G, B, A.
#ifndef V4D_IMAGE_H_
#define V4D_IMAGE_H_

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

}  // namespace v4d

#endif  // V4D_IMAGE_H_
