// In-memory RGBA images: 8-bit (PNG, display, E_A/E_T comparison) and float (OpenEXR, linear
// partial images). Rows top to bottom, pixels left to right, channels R, G, B, A.
#ifndef V4D_IMAGE_H_
#define V4D_IMAGE_H_

#include <cstddef>
#include <cstdint>
#include <vector>

namespace v4d {

struct ImageRgba8 {
  uint32_t width = 0, height = 0;
  std::vector<uint8_t> pixels;  // 4·width·height
  ImageRgba8() = default;
  ImageRgba8(uint32_t w, uint32_t h) : width(w), height(h), pixels(size_t{4} * w * h, 0) {}
  uint8_t* at(uint32_t x, uint32_t y) { return &pixels[(size_t{y} * width + x) * 4]; }
  const uint8_t* at(uint32_t x, uint32_t y) const { return &pixels[(size_t{y} * width + x) * 4]; }
  friend bool operator==(const ImageRgba8&, const ImageRgba8&) = default;
};

struct ImageRgbaF {
  uint32_t width = 0, height = 0;
  std::vector<float> pixels;  // 4·width·height
  ImageRgbaF() = default;
  ImageRgbaF(uint32_t w, uint32_t h) : width(w), height(h), pixels(size_t{4} * w * h, 0.0f) {}
  float* at(uint32_t x, uint32_t y) { return &pixels[(size_t{y} * width + x) * 4]; }
  const float* at(uint32_t x, uint32_t y) const { return &pixels[(size_t{y} * width + x) * 4]; }
  friend bool operator==(const ImageRgbaF&, const ImageRgbaF&) = default;
};

// Clamps to [0, 1] and rounds to nearest: v8 = round(255·clamp(v)).
ImageRgba8 to_rgba8(const ImageRgbaF& image);
ImageRgbaF to_rgba_float(const ImageRgba8& image);

}  // namespace v4d

#endif  // V4D_IMAGE_H_
