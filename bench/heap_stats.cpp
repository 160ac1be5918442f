#include "heap_stats.hpp"

#include <malloc.h>

#include <cstdlib>

namespace {
bool g_active = false;
std::size_t g_allocations = 0;
long long g_held = 0, g_peak = 0;  // bytes, relative to the start of the measurement

inline void on_alloc(void* p) {
  if (!g_active || !p) return;
  ++g_allocations;
  g_held += static_cast<long long>(malloc_usable_size(p));
  if (g_held > g_peak) g_peak = g_held;
}
inline void on_free(void* p) {
  if (g_active && p) g_held -= static_cast<long long>(malloc_usable_size(p));
}
}  // namespace

namespace tandem::bench {
HeapStats::HeapStats() {
  g_allocations = 0;
  g_held = g_peak = 0;
  g_active = true;
}
HeapStats::~HeapStats() { g_active = false; }
std::size_t HeapStats::allocations() const { return g_allocations; }
std::size_t HeapStats::peak_bytes() const { return static_cast<std::size_t>(g_peak); }
}  // namespace tandem::bench

// Under AddressSanitizer (which owns malloc) nothing is interposed and the counters stay 0.
#if !defined(__SANITIZE_ADDRESS__)
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  void* p = __libc_malloc(n);
  on_alloc(p);
  return p;
}
void* calloc(std::size_t a, std::size_t b) {
  void* p = __libc_calloc(a, b);
  on_alloc(p);
  return p;
}
void* realloc(void* q, std::size_t n) {
  on_free(q);
  void* p = __libc_realloc(q, n);
  if (!p && q) on_alloc(q);  // failed: the old block is still held
  on_alloc(p);
  return p;
}
void* aligned_alloc(std::size_t al, std::size_t n) {
  void* p = __libc_memalign(al, n);
  on_alloc(p);
  return p;
}
void* memalign(std::size_t al, std::size_t n) {
  void* p = __libc_memalign(al, n);
  on_alloc(p);
  return p;
}
int posix_memalign(void** out, std::size_t al, std::size_t n) {
  void* p = __libc_memalign(al, n);
  if (!p) return 12;  // ENOMEM
  on_alloc(p);
  *out = p;
  return 0;
}
void free(void* p) {
  on_free(p);
  __libc_free(p);
}
}
#endif
