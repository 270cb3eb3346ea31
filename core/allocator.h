// Process-wide allocator settings for programs that run the networks.
#pragma once

namespace ngdf {

// Eigen's matrix products allocate their packing buffers (megabytes) on every call; glibc serves
// such sizes with mmap and returns them on free, so every product page-faults its buffers in
// again (measured: a fifth of the encoder's time). Keeping large blocks on the heap and not
// trimming it removes that. Call once at the start of main(); a no-op outside glibc.
void KeepLargeAllocationsOnTheHeap();

}  // namespace ngdf
