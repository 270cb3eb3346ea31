#include "core/allocator.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace ngdf {

void KeepLargeAllocationsOnTheHeap() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's maximum
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_TOP_PAD, 64 << 20);
#endif
}

}  // namespace ngdf
