#include "v4d/image.h"

#include <cmath>

namespace v4d {

ImageRgba8 to_rgba8(const ImageRgbaF& image) {
  ImageRgba8 out(image.width, image.height);
  for (size_t i = 0; i < image.pixels.size(); ++i) {
    float v = image.pixels[i];
    v = std::isnan(v) ? 0.0f : (v < 0.0f ? 0.0f : (v > 1.0f ? 1.0f : v));
    out.pixels[i] = static_cast<uint8_t>(std::lround(v * 255.0f));
  }
  return out;
}

ImageRgbaF to_rgba_float(const ImageRgba8& image) {
  ImageRgbaF out(image.width, image.height);
  for (size_t i = 0; i < image.pixels.size(); ++i) out.pixels[i] = image.pixels[i] / 255.0f;
  return out;
}

}  // namespace v4d
