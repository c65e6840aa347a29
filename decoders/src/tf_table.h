// A transfer function resampled for one render: colour and corrected opacity in a table over the
// TF's value span, looked up with linear interpolation between entries, plus the range query that
// decides whether a region of values is entirely transparent — answered from the same table, so a
// skipped region is exactly one whose samples would all have looked up opacity 0.
#ifndef RENDER_SRC_TF_TABLE_H_
#define RENDER_SRC_TF_TABLE_H_

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "float4.h"
#include "render/transfer_function.h"

namespace render::internal {

class TfTable {
 public:
  static constexpr int kEntries = 4096;

  // opacity_exponent = Δ / unit_distance.
  TfTable(const TransferFunction& tf, double opacity_exponent);

  struct Entry {
    Float4 rgba;  // colour, then opacity corrected for the sample distance
    float raw;    // the TF's opacity before correction (for gradient-opacity factors)
  };

  // The interpolated entry for `value`.
  [[gnu::always_inline]] Entry at(float value) const {
    float u = (value - lo_) * inv_step_;
    u = u < 0.0f ? 0.0f : (u > kMaxU ? kMaxU : u);
    if (!(u == u)) u = 0.0f;  // NaN voxels (f32) classify as the lowest value
    const int i = static_cast<int>(u);
    const float w = u - static_cast<float>(i);
    const float* raw = raw_pairs_.data() + 2 * i;
    return {lerp4(rgba_[i], rgba_[i + 1], w), raw[0] + w * (raw[1] - raw[0])};
  }
  // at() of four values at once, with per lane the same arithmetic: the entries' colour and
  // corrected opacity in rgba[lane], their raw opacities side by side in raw.
  [[gnu::always_inline]] void at4(Float4 value, Float4 rgba[4], Float4& raw) const {
    Float4 u = (value - lo_) * inv_step_;
    const Float4 zero{}, top = Float4{} + kMaxU;
    u = select4(u < zero, zero, select4(u > top, top, u));
    u = select4(u == u, u, zero);  // NaN voxels (f32) classify as the lowest value
    const Int4 i = __builtin_convertvector(u, Int4);
    const Float4 w = u - __builtin_convertvector(i, Float4);
    for (int l = 0; l < 4; ++l) rgba[l] = lerp4(rgba_[i[l]], rgba_[i[l] + 1], w[l]);
    Float4 raw0, raw1;
    load_pairs(raw_pairs_.data(), i, raw0, raw1);
    raw = raw0 + w * (raw1 - raw0);
  }
  // Whether every value in [lo, hi] looks up opacity 0.
  bool transparent(float lo, float hi) const;
  // Corrected opacity for a raw opacity (after a gradient factor).
  float correct(float raw) const { return raw >= 1.0f ? 1.0f : 1.0f - std::pow(1.0f - raw, exponent_); }

 private:
  static constexpr float kMaxU = static_cast<float>(kEntries - 1) - 1e-3f;
  int index_floor(float value) const;
  std::vector<Float4> rgba_;
  std::vector<float> raw_pairs_;  // the TF's opacities before correction, as pairs (load_pairs)
  std::vector<int> next_nonzero_;  // first entry ≥ i with alpha > 0, or kEntries
  float lo_ = 0, inv_step_ = 1, exponent_ = 1;
};

}  // namespace render::internal

#endif  // RENDER_SRC_TF_TABLE_H_
