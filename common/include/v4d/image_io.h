// Image files: PNG (8-bit RGBA, libpng) for display and comparison; OpenEXR (half or float RGBA)
// for linear, high-dynamic-range partial images. Writers are atomic (see atomic_file.h).
#ifndef V4D_IMAGE_IO_H_
#define V4D_IMAGE_IO_H_

#include <filesystem>

#include "v4d/image.h"
#include "v4d/status.h"

namespace v4d {

Status write_png(const ImageRgba8& image, const std::filesystem::path& path);
// Reads any PNG (grey, palette, 16-bit ...) converted to 8-bit RGBA.
Result<ImageRgba8> read_png(const std::filesystem::path& path);

enum class ExrPixelType { kHalf, kFloat };
Status write_exr(const ImageRgbaF& image, const std::filesystem::path& path,
                 ExrPixelType pixel_type = ExrPixelType::kHalf);
// Reads the R, G, B, A channels of an OpenEXR file as float (missing channels read as 0, A as 1).
Result<ImageRgbaF> read_exr(const std::filesystem::path& path);

}  // namespace v4d

#endif  // V4D_IMAGE_IO_H_
