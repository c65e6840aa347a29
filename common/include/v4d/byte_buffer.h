// ByteBuffer: a std::vector of bytes whose resize does not zero what it adds.
//
// Decoders size a buffer and then write every byte of it; std::vector<uint8_t> would clear the
// memory first, which on voxel data is a measurable share of decoding (a memset of every block).
// Buffers of kLargeAllocationBytes and more (whole volumes) go on huge pages (large_allocation.h).
#ifndef V4D_BYTE_BUFFER_H_
#define V4D_BYTE_BUFFER_H_

#include <cstdint>
#include <memory>
#include <new>
#include <utility>
#include <vector>

#include "v4d/large_allocation.h"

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
  T* allocate(size_t n) {
    if (n < kLargeAllocationBytes / sizeof(T)) return std::allocator<T>::allocate(n);
    if (n > SIZE_MAX / sizeof(T)) throw std::bad_array_new_length();
    void* memory = allocate_large(n * sizeof(T));
    if (!memory) throw std::bad_alloc();
    return static_cast<T*>(memory);
  }
  void deallocate(T* p, size_t n) noexcept {
    if (n < kLargeAllocationBytes / sizeof(T)) std::allocator<T>::deallocate(p, n);
    else free_large(p);
  }
};

using ByteBuffer = std::vector<uint8_t, DefaultInitAllocator<uint8_t>>;

}  // namespace v4d

#endif  // V4D_BYTE_BUFFER_H_
