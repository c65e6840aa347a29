#include "v4d/metrics.h"

#include <cstdlib>
#include <string>

namespace v4d {

Status ErrorAccumulator::add(const Volume& ref, const Volume& test) {
  V4D_RETURN_ERROR_IF(ref.dims() != test.dims() || ref.type() != test.type(),
                      ErrorCode::kInvalidArgument,
                      "cannot compare a " + to_string(ref.dims()) + " " +
                          voxel_type_name(ref.type()) + " volume with a " +
                          to_string(test.dims()) + " " + voxel_type_name(test.type()) + " one");
  visit_voxel_type(ref.type(), [&](auto tag) {
    using T = decltype(tag);
    add<T>(ref.voxels<T>(), test.voxels<T>());
  });
  return ok_status();
}

ErrorStats ErrorAccumulator::stats(double peak) const {
  ErrorStats s;
  s.count = count_;
  if (count_ == 0) return s;
  s.max_abs_error = max_abs_;
  s.rmse = std::sqrt(sum_sq_ / static_cast<double>(count_));
  s.ref_min = min_;
  s.ref_max = max_;
  if (peak <= 0) peak = max_ - min_;
  if (s.rmse == 0) {
    s.psnr_db = std::numeric_limits<double>::infinity();
  } else {
    s.psnr_db = peak > 0 ? 20.0 * std::log10(peak / s.rmse) : 0.0;
  }
  return s;
}

Result<ErrorStats> compare_volumes(const Volume& ref, const Volume& test, double peak) {
  ErrorAccumulator acc;
  V4D_RETURN_IF_ERROR(acc.add(ref, test));
  return acc.stats(peak);
}

Result<ImageError> image_error(const ImageRgba8& ref, const ImageRgba8& test, double threshold,
                               int levels) {
  V4D_RETURN_ERROR_IF(ref.width != test.width || ref.height != test.height,
                      ErrorCode::kInvalidArgument,
                      "images differ in size: " + std::to_string(ref.width) + "x" +
                          std::to_string(ref.height) + " vs " + std::to_string(test.width) + "x" +
                          std::to_string(test.height));
  V4D_RETURN_ERROR_IF(levels < 2, ErrorCode::kInvalidArgument, "levels must be at least 2");
  V4D_RETURN_ERROR_IF(ref.pixels.size() != size_t{4} * ref.width * ref.height ||
                          test.pixels.size() != ref.pixels.size(),
                      ErrorCode::kInvalidArgument, "image pixel buffer does not match its size");
  double sum_d = 0, sum_t = 0, max_d = 0;
  for (size_t p = 0; p < ref.pixels.size(); p += 4) {
    int diff = 0;
    for (int c = 0; c < 3; ++c) diff += std::abs(int{ref.pixels[p + c]} - int{test.pixels[p + c]});
    const double d = diff / 3.0;
    sum_d += d;
    sum_t += d > threshold ? d - threshold : 0.0;
    max_d = d > max_d ? d : max_d;
  }
  return ImageError{sum_d / (levels - 1), sum_t / (levels - 1), max_d};
}

}  // namespace v4d
