// Large buffers on transparent huge pages. A fresh buffer is first touched by whatever fills it
// (a decoder writing a volume, the ray-caster its gradients), and on Linux faulting it in as
// 4 KiB pages can cost more than filling it: the ray-caster's gradient volume of 128 MiB took
// 480–530 ms per step that way and 260–300 ms on huge pages (2026-12-17 renderer results).
#ifndef V4D_LARGE_ALLOCATION_H_
#define V4D_LARGE_ALLOCATION_H_

#include <cstddef>

namespace v4d {

inline constexpr size_t kHugePageBytes = size_t{2} << 20;
// Buffers from this size up go on huge pages (ByteBuffer): whole volumes, not blocks.
inline constexpr size_t kLargeAllocationBytes = size_t{16} << 20;

// `bytes` on 2 MiB-aligned memory marked for huge pages where the OS has them (a hint: without
// them all works the same); nullptr when out of memory. Free with free_large.
void* allocate_large(size_t bytes);
void free_large(void* memory);

}  // namespace v4d

#endif  // V4D_LARGE_ALLOCATION_H_
