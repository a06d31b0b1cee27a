#pragma once

// The Riccati engine's blocks of all its stages, in one allocation. At long horizons
// they are megabytes, which the recursion sweeps about ten times an iteration, and with
// 4 KiB pages a sweep outgrows the TLB: an allocation of 2 MiB or more is aligned to
// 2 MiB and, on Linux, asks for transparent huge pages (madvise, which the kernel may
// refuse; the pages work either way).

#include <cstddef>
#include <cstdlib>
#include <memory>

#include <Eigen/Core>

namespace ampc::internal {

// Frees an arena (std::aligned_alloc's memory).
struct FreeBlocks {
  void operator()(double* p) const { std::free(p); }
};
// An arena of doubles.
using BlockArena = std::unique_ptr<double, FreeBlocks>;

// An arena of `count` doubles (uninitialized), aligned to cache lines, or to huge pages
// from 2 MiB on. @throws std::bad_alloc when the memory is not there.
BlockArena AllocateBlocks(size_t count);

// A rows × cols block's share of an arena: whole cache lines (8 doubles).
inline Eigen::Index BlockSize(Eigen::Index rows, Eigen::Index cols) {
  return (rows * cols + 7) / 8 * 8;
}

}  // namespace ampc::internal
