// Four floats in one SSE register (GCC/Clang vector extension): the kernel interpolates a voxel's
// value and gradient, or a TF entry's colour and opacity, with one instruction per operation.
// Each lane is ordinary IEEE single-precision arithmetic, so results match the scalar code.
#ifndef RENDER_SRC_FLOAT4_H_
#define RENDER_SRC_FLOAT4_H_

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

}  // namespace render::internal

#endif  // RENDER_SRC_FLOAT4_H_
