// Four floats in one SSE register (GCC/Clang vector extension): the kernel interpolates a voxel's
// value and gradient, or a TF entry's colour and opacity, with one instruction per operation.
// Each lane is ordinary IEEE single-precision arithmetic, so results match the scalar code.
#ifndef RENDER_SRC_FLOAT4_H_
#define RENDER_SRC_FLOAT4_H_

namespace render::internal {

typedef float Float4 __attribute__((vector_size(16)));

[[gnu::always_inline]] inline Float4 lerp4(Float4 a, Float4 b, float w) { return a + w * (b - a); }

}  // namespace render::internal

#endif  // RENDER_SRC_FLOAT4_H_
