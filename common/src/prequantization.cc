#include "prequantization.h"

#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

// The decoder's loops are simple enough that a wider vector unit speeds them up in proportion:
// on x86-64 GCC builds an AVX2 copy beside the baseline (SSE2) one, picked at load time. Both
// compute the same integers, so the output does not depend on the machine. Not under
// ThreadSanitizer: the loader runs the clones' resolvers before its runtime is up, and they crash.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && defined(__linux__) && !defined(__SANITIZE_THREAD__)
#define V4D_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define V4D_VECTOR_CLONES
#endif

namespace v4d::prequant {
namespace {

template <class T>
[[gnu::always_inline]] inline void dequantize_as(const uint32_t* m, uint32_t q, std::span<T> out) {
  constexpr int32_t lo = std::numeric_limits<T>::min(), hi = std::numeric_limits<T>::max();
  const int32_t w = static_cast<int32_t>(2 * q + 1);
  // Bin numbers beyond these give lo resp. hi once multiplied: clamping m first keeps the
  // product below 2^18 in magnitude (|m·w| ≤ 2^16 + 2^17), where float arithmetic is exact.
  // Float because baseline x86-64 (SSE2) vectorizes float multiply, min and max but not their
  // 32-bit integer forms; the result is the same.
  const float m_lo = static_cast<float>(lo / w - 1), m_hi = static_cast<float>(hi / w + 1);
  const float wf = static_cast<float>(w), lo_f = lo, hi_f = hi;
  for (size_t i = 0; i < out.size(); ++i) {
    const float k = std::clamp(static_cast<float>(static_cast<int32_t>(m[i])), m_lo, m_hi);
    out[i] = static_cast<T>(static_cast<int32_t>(std::clamp(k * wf, lo_f, hi_f)));
  }
}

}  // namespace

V4D_VECTOR_CLONES void dequantize(const uint32_t* m, uint32_t q, std::span<uint8_t> out) { dequantize_as(m, q, out); }
V4D_VECTOR_CLONES void dequantize(const uint32_t* m, uint32_t q, std::span<uint16_t> out) { dequantize_as(m, q, out); }
V4D_VECTOR_CLONES void dequantize(const uint32_t* m, uint32_t q, std::span<int16_t> out) { dequantize_as(m, q, out); }

namespace {

template <class T>
void dequantize_wide(const uint32_t* m, uint32_t q, std::span<T> out) {
  constexpr int64_t lo = std::numeric_limits<T>::min(), hi = std::numeric_limits<T>::max();
  const int64_t w = 2 * int64_t{q} + 1;  // |m·w| ≤ 2^31 · 2^32 (any u32 q): exact in 64 bits
  for (size_t i = 0; i < out.size(); ++i) {
    out[i] = static_cast<T>(std::clamp(int64_t{static_cast<int32_t>(m[i])} * w, lo, hi));
  }
}

}  // namespace

void dequantize(const uint32_t* m, uint32_t q, std::span<int32_t> out) { dequantize_wide(m, q, out); }
void dequantize(const uint32_t* m, uint32_t q, std::span<uint32_t> out) { dequantize_wide(m, q, out); }

void write_codes(std::span<const uint32_t> d, ByteBuffer& codes) {
  const size_t n = d.size();
  size_t escapes = 0;
  for (uint32_t v : d) escapes += zigzag(v) >= kLongCode;
  codes.resize(n + 4 * escapes);
  uint8_t* tail = codes.data() + n;
  for (size_t i = 0; i < n; ++i) {
    const uint32_t c = zigzag(d[i]);
    if (c < kLongCode) {
      codes[i] = static_cast<uint8_t>(c);
    } else {
      codes[i] = kLongCode;
      for (int b = 0; b < 4; ++b) *tail++ = static_cast<uint8_t>(c >> (8 * b));
    }
  }
}

V4D_VECTOR_CLONES bool read_codes(std::span<const uint8_t> stream, std::span<uint32_t> d) {
  const size_t n = d.size();
  if (stream.size() < n) return false;
  const uint8_t* bytes = stream.data();
  size_t escapes = 0;
  for (size_t i = 0; i < n; ++i) {
    d[i] = unzigzag(bytes[i]);
    escapes += bytes[i] == kLongCode;
  }
  if (stream.size() - n != 4 * escapes) return false;
  const uint8_t* tail = bytes + n;
  for (size_t i = 0; escapes > 0 && i < n; ++i) {
    if (bytes[i] != kLongCode) continue;
    d[i] = unzigzag(uint32_t{tail[0]} | uint32_t{tail[1]} << 8 | uint32_t{tail[2]} << 16 | uint32_t{tail[3]} << 24);
    tail += 4;
    --escapes;
  }
  return true;
}

void difference(const uint32_t* m, Dims s, uint8_t axes, uint32_t* r) {
  const size_t sx = s.x, sy = s.y, slice = sx * sy, n = slice * s.z;
  if (axes & kAxisX) {
    for (size_t row = 0; row < n; row += sx) {
      r[row] = m[row];
      for (size_t x = 1; x < sx; ++x) r[row + x] = m[row + x] - m[row + x - 1];
    }
  } else {
    std::memcpy(r, m, n * sizeof(uint32_t));
  }
  // From the last row (slice) back, so that each subtracts a neighbour not yet differenced.
  if (axes & kAxisY) {
    for (size_t z = 0; z < s.z; ++z) {
      uint32_t* base = r + z * slice;
      for (size_t y = sy - 1; y >= 1; --y) {
        uint32_t* row = base + y * sx;
        const uint32_t* above = row - sx;
        for (size_t x = 0; x < sx; ++x) row[x] -= above[x];
      }
    }
  }
  if (axes & kAxisZ) {
    for (size_t z = s.z - 1; z >= 1; --z) {
      uint32_t* cur = r + z * slice;
      const uint32_t* below = cur - slice;
      for (size_t i = 0; i < slice; ++i) cur[i] -= below[i];
    }
  }
}

#if defined(__SSE2__)
namespace {

// The prefix sums along x of the four rows of sx voxels from `r`. A row's sum is one chain of
// dependent additions, a voxel at a time: here 4×4 tiles of the rows are transposed, so that the
// additions run between registers, four rows side by side, and the chain takes a step per four
// voxels. Integer additions wrap, so the order changes nothing. MVD's KeyBlocks of 32×32×16
// spent 70 % of their integration in the chains.
[[gnu::always_inline]] inline void integrate_four_rows(uint32_t* r, size_t sx) {
  uint32_t* rows[4] = {r, r + sx, r + 2 * sx, r + 3 * sx};
  __m128i sum = _mm_setzero_si128();  // lane i: row i's sum so far
  size_t x = 0;
  for (; x + 4 <= sx; x += 4) {
    __m128 t[4];
    for (int i = 0; i < 4; ++i) t[i] = _mm_castsi128_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(rows[i] + x)));
    _MM_TRANSPOSE4_PS(t[0], t[1], t[2], t[3]);  // t[j]: voxel x + j of the four rows
    for (int j = 0; j < 4; ++j) {
      sum = _mm_add_epi32(sum, _mm_castps_si128(t[j]));
      t[j] = _mm_castsi128_ps(sum);
    }
    _MM_TRANSPOSE4_PS(t[0], t[1], t[2], t[3]);
    for (int i = 0; i < 4; ++i) _mm_storeu_si128(reinterpret_cast<__m128i*>(rows[i] + x), _mm_castps_si128(t[i]));
  }
  if (x == sx) return;
  alignas(16) uint32_t acc[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(acc), sum);
  for (int i = 0; i < 4; ++i)
    for (size_t k = x; k < sx; ++k) rows[i][k] = acc[i] += rows[i][k];
}

}  // namespace
#endif

V4D_VECTOR_CLONES void integrate(uint32_t* r, Dims s, uint8_t axes) {
  const size_t sx = s.x, sy = s.y, slice = sx * sy, n = slice * s.z;
  if (axes & kAxisX) {
    size_t row = 0;
#if defined(__SSE2__)
    for (; row + 4 * sx <= n; row += 4 * sx) integrate_four_rows(r + row, sx);
#endif
    for (; row < n; row += sx) {
      uint32_t acc = r[row];
      for (size_t x = 1; x < sx; ++x) r[row + x] = acc += r[row + x];
    }
  }
  if (axes & kAxisY) {
    for (size_t z = 0; z < s.z; ++z) {
      uint32_t* base = r + z * slice;
      for (size_t y = 1; y < sy; ++y) {
        uint32_t* row = base + y * sx;
        const uint32_t* above = row - sx;
        for (size_t x = 0; x < sx; ++x) row[x] += above[x];
      }
    }
  }
  if (axes & kAxisZ) {
    for (size_t z = 1; z < s.z; ++z) {
      uint32_t* cur = r + z * slice;
      const uint32_t* below = cur - slice;
      for (size_t i = 0; i < slice; ++i) cur[i] += below[i];
    }
  }
}

}  // namespace v4d::prequant
