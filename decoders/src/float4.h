// Four floats in one SSE register (GCC/Clang vector extension): the kernel interpolates a voxel's
// value and gradient, or a TF entry's colour and opacity, with one instruction per operation.
// Each lane is ordinary IEEE single-precision arithmetic, so results match the scalar code.
#ifndef RENDER_SRC_FLOAT4_H_
#define RENDER_SRC_FLOAT4_H_

#include <xmmintrin.h>

#include <cstdint>

namespace render::internal {

typedef float Float4 __attribute__((vector_size(16)));
// Four lanes of int32: indices, and the masks (all ones or all zeros per lane) that comparisons
// of Float4 give.
typedef int32_t Int4 __attribute__((vector_size(16)));

[[gnu::always_inline]] inline Float4 lerp4(Float4 a, Float4 b, float w) { return a + w * (b - a); }
// Per lane: mask ? a : b, bit for bit.
[[gnu::always_inline]] inline Float4 select4(Int4 mask, Float4 a, Float4 b) {
  return reinterpret_cast<Float4>((mask & reinterpret_cast<Int4>(a)) | (~mask & reinterpret_cast<Int4>(b)));
}
[[gnu::always_inline]] inline Int4 select4(Int4 mask, Int4 a, Int4 b) { return (mask & a) | (~mask & b); }

// A lookup table read with linear interpolation keeps each entry beside the next: pair i is
// (f(i), f(i + 1)) at pairs[2i], pairs[2i + 1], so that the two entries one lookup reads load
// together. Per lane: lo = f(i), hi = f(i + 1), from four 8-byte loads rather than eight lone
// floats inserted one by one.
[[gnu::always_inline]] inline void load_pairs(const float* pairs, Int4 i, Float4& lo, Float4& hi) {
  const __m128 p01 = _mm_loadh_pi(_mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(pairs + 2 * i[0])),
                                  reinterpret_cast<const __m64*>(pairs + 2 * i[1]));
  const __m128 p23 = _mm_loadh_pi(_mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(pairs + 2 * i[2])),
                                  reinterpret_cast<const __m64*>(pairs + 2 * i[3]));
  lo = _mm_shuffle_ps(p01, p23, _MM_SHUFFLE(2, 0, 2, 0));
  hi = _mm_shuffle_ps(p01, p23, _MM_SHUFFLE(3, 1, 3, 1));
}

}  // namespace render::internal

#endif  // RENDER_SRC_FLOAT4_H_
