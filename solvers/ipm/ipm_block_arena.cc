// The Riccati engine's block arena (ipm_block_arena_internal.h).

#include <algorithm>
#include <cstdlib>
#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "ampc/solvers/ipm/ipm_block_arena_internal.h"

namespace ampc::internal {

BlockArena AllocateBlocks(size_t count) {
  constexpr size_t kHugePage = size_t{2} << 20;
  constexpr size_t kLine = 64;
  const size_t bytes = std::max<size_t>(count * sizeof(double), kLine);
  const size_t align = bytes >= kHugePage ? kHugePage : kLine;
  const size_t size = (bytes + align - 1) / align * align;
  void* p = std::aligned_alloc(align, size);
  if (p == nullptr) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (align == kHugePage) madvise(p, size, MADV_HUGEPAGE);  // A hint; errors ignored.
#endif
  return BlockArena(static_cast<double*>(p));
}

}  // namespace ampc::internal
