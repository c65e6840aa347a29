// The prequantized coding's arithmetic (spec/block_coding.md, coding 5): integer voxels are
// quantized *before* prediction, onto bins of width w = 2q + 1, and the bin numbers m are coded
// losslessly as differences along a chosen set of axes.
//
// Why not the closed-loop quantizer of coding 2: there every voxel's prediction needs the decoded
// voxels before it, a dependency chain of several multiply-add-clamp steps per voxel that bounds
// the decoder at about 4 ns per voxel. Here the decoder's inverse of the differences is a prefix
// sum along each chosen axis (one add per voxel, the y and z ones vectorizable) followed by one
// multiply and clamp per voxel, independent of its neighbours. The bound holds by construction:
// |v − m·w| ≤ q for m = floor((v + q) / w), and clamping to the type's range moves a value only
// towards v.
//
// All arithmetic on bin numbers and differences is modulo 2^32 (uint32_t), so that any code stream,
// hostile ones included, decodes to a defined result; the encoder uses the same arithmetic, which
// makes the inverse exact.
#ifndef V4D_COMMON_SRC_PREQUANTIZATION_H_
#define V4D_COMMON_SRC_PREQUANTIZATION_H_

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>

#include "v4d/byte_buffer.h"
#include "v4d/volume.h"

namespace v4d::prequant {

// Bit set of the axes along which bin numbers are differenced: 1 x, 2 y, 4 z. 7 is the 3D
// Lorenzo predictor, 3 the 2D one, 1 the previous voxel, 0 none.
constexpr uint8_t kAxisX = 1, kAxisY = 2, kAxisZ = 4, kAllAxes = 7;

inline uint32_t zigzag(uint32_t d) { return (d << 1) ^ (0u - (d >> 31)); }
inline uint32_t unzigzag(uint32_t c) { return (c >> 1) ^ (0u - (c & 1)); }

// m[i] = floor((v[i] + q) / (2q + 1)) as a two's-complement uint32_t.
template <class T>
void prequantize(std::span<const T> v, uint32_t q, uint32_t* m) {
  if constexpr (sizeof(T) == 4) {
    // i32 / u32: v + q needs 64 bits; the quotient (1 ≤ q ≤ 2^30, so w ≥ 3) fits 32 bits signed.
    const int64_t w = 2 * int64_t{q} + 1;
    for (size_t i = 0; i < v.size(); ++i) {
      const int64_t a = static_cast<int64_t>(v[i]) + q;
      const int64_t k = a / w - ((a % w != 0) && (a < 0));
      m[i] = static_cast<uint32_t>(k);
    }
    return;
  }
  const int32_t w = static_cast<int32_t>(2 * q + 1);
  const double inverse = 1.0 / w;
  for (size_t i = 0; i < v.size(); ++i) {
    // |v + q| < 2^17: the product is within one of the quotient; the two steps fix that.
    const int32_t a = static_cast<int32_t>(v[i]) + static_cast<int32_t>(q);
    int32_t k = static_cast<int32_t>(std::floor(a * inverse));
    k += (k + 1) * w <= a;
    k -= k * w > a;
    m[i] = static_cast<uint32_t>(k);
  }
}

// r = the differences of m along `axes` (x fastest, then y, then z; neighbours outside the block
// are 0). r and m must not overlap.
void difference(const uint32_t* m, Dims s, uint8_t axes, uint32_t* r);

// Inverse of difference(), in place: prefix sums along `axes`.
void integrate(uint32_t* r, Dims s, uint8_t axes);

// out[i] = clamp(m[i] · w, lo, hi) with m[i] read as a signed 32-bit integer and lo, hi the
// range of the voxel type.
void dequantize(const uint32_t* m, uint32_t q, std::span<uint8_t> out);
void dequantize(const uint32_t* m, uint32_t q, std::span<uint16_t> out);
void dequantize(const uint32_t* m, uint32_t q, std::span<int16_t> out);
// i32 / u32: the product m·w in 64-bit integer arithmetic.
void dequantize(const uint32_t* m, uint32_t q, std::span<int32_t> out);
void dequantize(const uint32_t* m, uint32_t q, std::span<uint32_t> out);

// The code stream: one byte per voxel, zigzag(d) itself when below kLongCode; kLongCode says
// that zigzag(d) is the next u32 of the escape list after the n bytes. Unlike varints, the byte
// plane converts to differences in one branch-free (vectorizable) pass.
constexpr uint8_t kLongCode = 255;
void write_codes(std::span<const uint32_t> d, ByteBuffer& codes);
// Fills `d` with the differences; false if the stream's size does not match its escapes.
bool read_codes(std::span<const uint8_t> stream, std::span<uint32_t> d);

}  // namespace v4d::prequant

#endif  // V4D_COMMON_SRC_PREQUANTIZATION_H_
