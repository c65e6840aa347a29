// PNG through libpng's simplified API (png_image), which handles every colour type for us.
#include <png.h>

#include <cstring>
#include <string>

#include "v4d/atomic_file.h"
#include "v4d/byte_source.h"
#include "v4d/image_io.h"

namespace v4d {

Status write_png(const ImageRgba8& image, const std::filesystem::path& path) {
  V4D_RETURN_ERROR_IF(image.width == 0 || image.height == 0 ||
                          image.pixels.size() != size_t{4} * image.width * image.height,
                      ErrorCode::kInvalidArgument, "cannot write an empty or inconsistent image");
  png_image png;
  std::memset(&png, 0, sizeof(png));
  png.version = PNG_IMAGE_VERSION;
  png.width = image.width;
  png.height = image.height;
  png.format = PNG_FORMAT_RGBA;
  png_alloc_size_t size = 0;
  // First call sizes the buffer, second fills it.
  if (!png_image_write_to_memory(&png, nullptr, &size, 0, image.pixels.data(), 0, nullptr)) {
    return Status(ErrorCode::kInternal, std::string("libpng: ") + png.message);
  }
  std::vector<uint8_t> encoded(size);
  if (!png_image_write_to_memory(&png, encoded.data(), &size, 0, image.pixels.data(), 0, nullptr)) {
    return Status(ErrorCode::kInternal, std::string("libpng: ") + png.message);
  }
  encoded.resize(size);
  return write_file_atomically(path, encoded);
}

Result<ImageRgba8> read_png(const std::filesystem::path& path) {
  V4D_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, read_file(path, uint64_t{1} << 30));
  png_image png;
  std::memset(&png, 0, sizeof(png));
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&png, bytes.data(), bytes.size())) {
    return Status(ErrorCode::kCorrupt, "'" + path.string() + "' is not a PNG: " + png.message);
  }
  // Cap what a hostile header can make us allocate (64 Mpixel).
  if (uint64_t{png.width} * png.height > (uint64_t{1} << 26)) {
    png_image_free(&png);
    return Status(ErrorCode::kLimitExceeded, "'" + path.string() + "' is larger than 64 Mpixel");
  }
  png.format = PNG_FORMAT_RGBA;
  ImageRgba8 image(png.width, png.height);
  if (!png_image_finish_read(&png, nullptr, image.pixels.data(), 0, nullptr)) {
    return Status(ErrorCode::kCorrupt, "'" + path.string() + "': " + png.message);
  }
  return image;
}

}  // namespace v4d
