// ByteBuffer: a std::vector of bytes whose resize does not zero what it adds.
//
// Decoders size a buffer and then write every byte of it; std::vector<uint8_t> would clear the
// memory first, which on voxel data is a measurable share of decoding (a memset of every block).
#ifndef V4D_BYTE_BUFFER_H_
#define V4D_BYTE_BUFFER_H_

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

namespace v4d {

// An allocator that default-initializes (for bytes: leaves alone) instead of value-initializing.
template <class T>
struct DefaultInitAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = DefaultInitAllocator<U>;
  };
  DefaultInitAllocator() = default;
  template <class U>
  DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}  // NOLINT: converting like std::allocator
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};

using ByteBuffer = std::vector<uint8_t, DefaultInitAllocator<uint8_t>>;

}  // namespace v4d

#endif  // V4D_BYTE_BUFFER_H_
