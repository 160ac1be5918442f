// Heap use of a piece of code, for the benchmarks' memory counters (bench/heap_stats.cpp interposes
// the C allocation functions, so Eigen's and the standard library's allocations are all seen).
// Not thread-safe: measure single-threaded code only.
#pragma once

#include <cstddef>

namespace tandem::bench {

/// Counts, while alive, the allocations made and the peak of the bytes held above what was held
/// when it started (malloc_usable_size of each block).
class HeapStats {
 public:
  HeapStats();
  ~HeapStats();
  HeapStats(const HeapStats&) = delete;
  HeapStats& operator=(const HeapStats&) = delete;
  std::size_t allocations() const;
  std::size_t peak_bytes() const;
};

}  // namespace tandem::bench
