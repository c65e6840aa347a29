#include "v4d/large_allocation.h"

#include <algorithm>
#include <cstdint>
#include <cstdlib>

#ifdef __linux__
#include <sys/mman.h>
#endif

namespace v4d {

void* allocate_large(size_t bytes) {
  if (bytes > SIZE_MAX - kHugePageBytes) return nullptr;
  // aligned_alloc needs a non-zero multiple of the alignment.
  const size_t rounded = std::max<size_t>(1, (bytes + kHugePageBytes - 1) / kHugePageBytes) * kHugePageBytes;
  void* memory = std::aligned_alloc(kHugePageBytes, rounded);
#ifdef __linux__
  if (memory) madvise(memory, rounded, MADV_HUGEPAGE);
#endif
  return memory;
}

void free_large(void* memory) { std::free(memory); }

}  // namespace v4d
