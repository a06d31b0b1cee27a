#include <cstddef>

#include "alloc_counter_internal.h"

// glibc's own entry points; the definitions below interpose malloc, calloc and realloc
// for this program only (operator new and Eigen both end in malloc) and count calls.
extern "C" void* __libc_malloc(std::size_t size);                 // NOLINT
extern "C" void* __libc_calloc(std::size_t n, std::size_t size);  // NOLINT
extern "C" void* __libc_realloc(void* p, std::size_t size);       // NOLINT

namespace {
long g_allocations = 0;  // This program's count of heap allocations.
}  // namespace

extern "C" void* malloc(std::size_t size) {  // NOLINT
  ++g_allocations;
  return __libc_malloc(size);
}
extern "C" void* calloc(std::size_t n, std::size_t size) {  // NOLINT
  ++g_allocations;
  return __libc_calloc(n, size);
}
extern "C" void* realloc(void* p, std::size_t size) {  // NOLINT
  ++g_allocations;
  return __libc_realloc(p, size);
}

namespace ampc::bench {
long AllocationCount() { return g_allocations; }
}  // namespace ampc::bench
