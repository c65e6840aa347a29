// The predictors of spec/block_coding.md, evaluated in storage order over one block.
//
// Every predictive coding (lossless predict-deflate, quantized) visits a block voxel by voxel and
// predicts each from the neighbours already visited. `scan_block` is that walk, written once: the
// faces of the block, where neighbours are missing, take the general path; the interior rows,
// most of a block, run a branch-free kernel with the predictor fixed at compile time. Both paths
// evaluate the same expression in the same order, so f32 predictions are bit-identical either way.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "v4d/volume.h"

namespace v4d::prediction {

enum class Predictor : uint8_t { kNone = 0, kLorenzo = 1, kFaceAverage = 2 };

// floor(a / b) for b > 0.
constexpr int64_t floor_div(int64_t a, int64_t b) { return a / b - ((a % b != 0) && (a < 0)); }

// floor(sum / count) of `count` voxels of type T. For integer voxels the sum is shifted by
// count·min(T) to be non-negative, so the floor is an unsigned division by a constant (a
// multiply), with no sign fix-up on the decoder's critical path.
template <class T, class Acc, int count>
[[gnu::always_inline]] inline Acc average_of(Acc sum) {
  if constexpr (std::is_floating_point_v<Acc>) {
    return sum / count;
  } else if constexpr (std::is_signed_v<Acc> && std::is_integral_v<T>) {
    constexpr int64_t lo = std::numeric_limits<T>::min();
    return static_cast<Acc>(static_cast<uint64_t>(sum - count * lo) / count) + lo;
  } else {
    return floor_div(sum, count);
  }
}

// Prediction of voxel i from v (voxels as Acc: int64 or double for the quantized coding, the
// voxel's unsigned bit pattern for the modular lossless one), with `left` = v[i − 1] as Acc when
// hx. hx/hy/hz say whether the neighbour at −x/−y/−z lies inside the block; missing neighbours
// count as 0. The terms are summed in the spec's order, which matters for f32.
template <Predictor P, class Acc, class T>
[[gnu::always_inline]] inline Acc predict_at(const T* v, size_t i, size_t sy, size_t sz, Acc left, bool hx,
                                             bool hy, bool hz) {
  auto at = [&](bool inside, size_t offset) -> Acc { return inside ? static_cast<Acc>(v[i - offset]) : Acc{0}; };
  const Acc x1 = hx ? left : Acc{0};
  if constexpr (P == Predictor::kNone) {
    return Acc{0};
  } else if constexpr (P == Predictor::kLorenzo) {
    return static_cast<Acc>(x1 + at(hy, sy) + at(hz, sz) - at(hx && hy, 1 + sy) - at(hx && hz, 1 + sz) -
                            at(hy && hz, sy + sz) + at(hx && hy && hz, 1 + sy + sz));
  } else {
    Acc sum{0};
    int count = 0;
    if (hx) sum += x1, ++count;
    if (hy) sum += at(true, sy), ++count;
    if (hz) sum += at(true, sz), ++count;
    // Constant divisors: on the faces of a block (count 1 or 2) a run-time division would cost
    // several times the interior's multiply-by-reciprocal.
    switch (count) {
      case 0: return Acc{0};
      case 1: return sum;
      case 2: return average_of<T, Acc, 2>(sum);
      default: return average_of<T, Acc, 3>(sum);
    }
  }
}

// Walks a block of shape s in storage order (x fastest). step(i, prediction) stores voxel i in v
// (an encoder predicting from its own input may leave v as it is) and returns the voxel as Acc,
// which the walk keeps in a register as the next voxel's −x neighbour: that breaks the
// store-to-load chain that otherwise bounds the decoder's speed.
template <Predictor P, class Acc, class T, class Step>
[[gnu::flatten]] void scan_block(const T* v, Dims s, Step&& step) {
  const size_t sy = s.x, sz = size_t{s.x} * s.y;
  size_t i = 0;
  for (uint32_t z = 0; z < s.z; ++z) {
    for (uint32_t y = 0; y < s.y; ++y) {
      const bool hy = y > 0, hz = z > 0;
      Acc left = step(i, predict_at<P, Acc>(v, i, sy, sz, Acc{0}, false, hy, hz));
      ++i;
      if (hy && hz) {
        for (uint32_t x = 1; x < s.x; ++x, ++i) left = step(i, predict_at<P, Acc>(v, i, sy, sz, left, true, true, true));
      } else {
        for (uint32_t x = 1; x < s.x; ++x, ++i) left = step(i, predict_at<P, Acc>(v, i, sy, sz, left, true, hy, hz));
      }
    }
  }
}

// scan_block with the predictor chosen at run time.
template <class Acc, class T, class Step>
void scan_block(Predictor p, const T* v, Dims s, Step&& step) {
  switch (p) {
    case Predictor::kNone: return scan_block<Predictor::kNone, Acc>(v, s, step);
    case Predictor::kLorenzo: return scan_block<Predictor::kLorenzo, Acc>(v, s, step);
    case Predictor::kFaceAverage: return scan_block<Predictor::kFaceAverage, Acc>(v, s, step);
  }
}

}  // namespace v4d::prediction
