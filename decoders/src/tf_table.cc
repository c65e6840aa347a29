#include "tf_table.h"

#include <algorithm>

namespace render::internal {

TfTable::TfTable(const TransferFunction& tf, double opacity_exponent) : exponent_(static_cast<float>(opacity_exponent)) {
  auto span = tf.value_span();
  if (!(span[1] > span[0])) span[1] = span[0] + 1;
  lo_ = static_cast<float>(span[0]);
  const double step = (span[1] - span[0]) / (kEntries - 1);
  inv_step_ = static_cast<float>(1.0 / step);
  rgba_.resize(kEntries);
  std::vector<float> raw(kEntries);
  for (int i = 0; i < kEntries; ++i) {
    const double v = span[0] + step * i;
    const auto c = tf.colour_at(v);
    const double a = tf.opacity_at(v);
    rgba_[i] = Float4{static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2]),
                      a <= 0 ? 0.0f : correct(static_cast<float>(a))};
    raw[i] = static_cast<float>(a);
  }
  // A lookup reads entries i and i + 1 for i ≤ kEntries − 2 (u ≤ kMaxU).
  raw_pairs_.resize(2 * (kEntries - 1));
  for (int i = 0; i + 1 < kEntries; ++i) raw_pairs_[2 * i] = raw[i], raw_pairs_[2 * i + 1] = raw[i + 1];
  next_nonzero_.assign(kEntries + 1, kEntries);
  for (int i = kEntries - 1; i >= 0; --i) next_nonzero_[i] = rgba_[i][3] > 0 ? i : next_nonzero_[i + 1];
}

int TfTable::index_floor(float value) const {
  float u = (value - lo_) * inv_step_;
  u = u < 0.0f ? 0.0f : (u > kMaxU ? kMaxU : u);
  return static_cast<int>(u);
}

bool TfTable::transparent(float lo, float hi) const {
  if (!(lo == lo) || !(hi == hi)) return false;
  // A lookup of v interpolates entries floor(u) and floor(u) + 1.
  const int first = index_floor(lo), last = index_floor(hi) + 1;
  return next_nonzero_[first] > last;
}

}  // namespace render::internal
