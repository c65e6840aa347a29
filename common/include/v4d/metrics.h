// Error metrics between a reference and a test signal: volumes (max abs error, RMSE, PSNR, the
// thesis's normalized Euclidean distance) and images (the thesis's E_A / E_T, after VTK's image
// regression test).
#ifndef V4D_METRICS_H_
#define V4D_METRICS_H_

#include <cmath>
#include <cstdint>
#include <limits>
#include <span>

#include "v4d/image.h"
#include "v4d/status.h"
#include "v4d/volume.h"

namespace v4d {

struct ErrorStats {
  uint64_t count = 0;        // values compared
  double max_abs_error = 0;  // max |ref − test|
  double rmse = 0;           // sqrt(mean (ref − test)²)
  // 20·log10(peak / RMSE), peak = the reference's value range (max − min) unless given;
  // +inf when the signals are identical, 0 when the peak is 0 but they differ.
  double psnr_db = std::numeric_limits<double>::infinity();
  double ref_min = 0, ref_max = 0;  // range of the reference values seen
};

// Accumulates error statistics over any number of (ref, test) chunks — the steps of a sequence,
// the blocks of a volume. Sums run in double in the order added, so the result is deterministic.
class ErrorAccumulator {
 public:
  template <class T>
  void add(std::span<const T> ref, std::span<const T> test);
  // Both volumes must have equal dims and type (kInvalidArgument otherwise).
  Status add(const Volume& ref, const Volume& test);
  // peak ≤ 0: use the reference range seen.
  ErrorStats stats(double peak = 0) const;

 private:
  uint64_t count_ = 0;
  double sum_sq_ = 0, max_abs_ = 0;
  double min_ = std::numeric_limits<double>::infinity();
  double max_ = -std::numeric_limits<double>::infinity();
};

template <class T>
void ErrorAccumulator::add(std::span<const T> ref, std::span<const T> test) {
  const size_t n = ref.size() < test.size() ? ref.size() : test.size();
  double sum_sq = 0, max_abs = max_abs_, lo = min_, hi = max_;
  for (size_t i = 0; i < n; ++i) {
    const double r = static_cast<double>(ref[i]);
    const double d = r - static_cast<double>(test[i]);
    sum_sq += d * d;
    max_abs = std::fabs(d) > max_abs ? std::fabs(d) : max_abs;
    lo = r < lo ? r : lo;
    hi = r > hi ? r : hi;
  }
  count_ += n;
  sum_sq_ += sum_sq;
  max_abs_ = max_abs;
  min_ = lo;
  max_ = hi;
}

// Error statistics between two volumes of equal dims and type.
Result<ErrorStats> compare_volumes(const Volume& ref, const Volume& test, double peak = 0);

// The thesis's normalized Euclidean distance between two blocks of M = a.size() voxels:
// NED = sqrt(Σ(aᵢ − bᵢ)²) / M. Precondition: a.size() == b.size() > 0.
template <class T>
double normalized_euclidean_distance(std::span<const T> a, std::span<const T> b) {
  double sum_sq = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double d = static_cast<double>(a[i]) - static_cast<double>(b[i]);
    sum_sq += d * d;
  }
  return std::sqrt(sum_sq) / static_cast<double>(a.size());
}

// Image regression error after the thesis (and VTK's regression test): per pixel
// Dᵢ = (|Δr| + |Δg| + |Δb|) / 3 on 8-bit values; E_A = ΣDᵢ / (L_c − 1);
// E_T = Σ max(Dᵢ − T, 0) / (L_c − 1). Alpha is ignored.
struct ImageError {
  double e_a = 0;
  double e_t = 0;
  double max_pixel_error = 0;  // max Dᵢ
};
Result<ImageError> image_error(const ImageRgba8& ref, const ImageRgba8& test,
                               double threshold = 5.0, int levels = 256);

}  // namespace v4d

#endif  // V4D_METRICS_H_
