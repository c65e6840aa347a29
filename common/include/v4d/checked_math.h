// Overflow-checked size arithmetic for sizes read from untrusted input.
#ifndef V4D_CHECKED_MATH_H_
#define V4D_CHECKED_MATH_H_

#include <cstdint>
#include <initializer_list>
#include <optional>

namespace v4d {

// a·b, or nullopt if it does not fit in 64 bits.
inline std::optional<uint64_t> checked_mul(uint64_t a, uint64_t b) {
  uint64_t r;
  if (__builtin_mul_overflow(a, b, &r)) return std::nullopt;
  return r;
}

// a+b, or nullopt if it does not fit in 64 bits.
inline std::optional<uint64_t> checked_add(uint64_t a, uint64_t b) {
  uint64_t r;
  if (__builtin_add_overflow(a, b, &r)) return std::nullopt;
  return r;
}

// The product of all factors, or nullopt on overflow.
inline std::optional<uint64_t> checked_product(std::initializer_list<uint64_t> factors) {
  uint64_t r = 1;
  for (uint64_t f : factors) {
    auto next = checked_mul(r, f);
    if (!next) return std::nullopt;
    r = *next;
  }
  return r;
}

}  // namespace v4d

#endif  // V4D_CHECKED_MATH_H_
