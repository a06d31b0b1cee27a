#pragma once

// Heap-allocation counter of a benchmark program (alloc_counter.cc interposes malloc,
// calloc and realloc), to check that a solve after setup does not allocate.

namespace ampc::bench {

/// Number of malloc/calloc/realloc calls so far.
long AllocationCount();

}  // namespace ampc::bench
