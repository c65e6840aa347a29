// OpenEXR through its C++ API. OpenEXR reports errors by exception: none escapes this file.
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <Imath/half.h>

#include <exception>
#include <string>
#include <vector>

#include "v4d/atomic_file.h"
#include "v4d/image_io.h"

namespace v4d {
namespace {
constexpr const char* kChannels[4] = {"R", "G", "B", "A"};
}  // namespace

Status write_exr(const ImageRgbaF& image, const std::filesystem::path& path,
                 ExrPixelType pixel_type) {
  V4D_RETURN_ERROR_IF(image.width == 0 || image.height == 0 ||
                          image.pixels.size() != size_t{4} * image.width * image.height,
                      ErrorCode::kInvalidArgument, "cannot write an empty or inconsistent image");
  V4D_ASSIGN_OR_RETURN(AtomicFile file, AtomicFile::create(path));
  try {
    const int w = static_cast<int>(image.width), h = static_cast<int>(image.height);
    Imf::Header header(w, h);
    const bool half = pixel_type == ExrPixelType::kHalf;
    const Imf::PixelType type = half ? Imf::HALF : Imf::FLOAT;
    for (const char* c : kChannels) header.channels().insert(c, Imf::Channel(type));
    std::vector<Imath::half> halves;
    Imf::FrameBuffer fb;
    const size_t pixel_stride = 4 * (half ? sizeof(Imath::half) : sizeof(float));
    if (half) {
      halves.assign(image.pixels.begin(), image.pixels.end());
    }
    for (int c = 0; c < 4; ++c) {
      char* base = half ? reinterpret_cast<char*>(halves.data() + c)
                        : reinterpret_cast<char*>(const_cast<float*>(image.pixels.data() + c));
      fb.insert(kChannels[c], Imf::Slice(type, base, pixel_stride, pixel_stride * w));
    }
    Imf::OutputFile out(file.temp_path().c_str(), header);
    out.setFrameBuffer(fb);
    out.writePixels(h);
  } catch (const std::exception& e) {
    return Status(ErrorCode::kIoError, "OpenEXR cannot write '" + path.string() + "': " + e.what());
  }
  return file.commit();
}

Result<ImageRgbaF> read_exr(const std::filesystem::path& path) {
  try {
    Imf::InputFile in(path.c_str());
    const Imath::Box2i dw = in.header().dataWindow();
    const int64_t w = int64_t{dw.max.x} - dw.min.x + 1, h = int64_t{dw.max.y} - dw.min.y + 1;
    V4D_RETURN_ERROR_IF(w <= 0 || h <= 0 || w * h > (int64_t{1} << 26), ErrorCode::kLimitExceeded,
                        "'" + path.string() + "' has an empty or over-large data window");
    ImageRgbaF image(static_cast<uint32_t>(w), static_cast<uint32_t>(h));
    Imf::FrameBuffer fb;
    const size_t pixel_stride = 4 * sizeof(float);
    // OpenEXR addresses slices by absolute pixel coordinates: shift the base by the window origin.
    char* origin = reinterpret_cast<char*>(image.pixels.data()) -
                   (int64_t{dw.min.x} + int64_t{dw.min.y} * w) * static_cast<int64_t>(pixel_stride);
    for (int c = 0; c < 4; ++c) {
      fb.insert(kChannels[c], Imf::Slice(Imf::FLOAT, origin + c * sizeof(float), pixel_stride,
                                         pixel_stride * w, 1, 1, c == 3 ? 1.0 : 0.0));
    }
    in.setFrameBuffer(fb);
    in.readPixels(dw.min.y, dw.max.y);
    return image;
  } catch (const std::exception& e) {
    return Status(ErrorCode::kCorrupt, "OpenEXR cannot read '" + path.string() + "': " + e.what());
  }
}

}  // namespace v4d
