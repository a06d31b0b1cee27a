#pragma once

// The hand-written C runtime of codegen/runtime/, compiled into the library as text by
// codegen/CMakeLists.txt (not installed).

#include <string>
#include <vector>

namespace ampc::codegen_internal {

/// One file of codegen/runtime/.
struct RuntimeFile {
  const char* name;  ///< File name ("ampc_cascade.c").
  const char* text;  ///< Its contents.
};

/// Every runtime file, in the order codegen/CMakeLists.txt lists them.
const std::vector<RuntimeFile>& RuntimeFiles();

}  // namespace ampc::codegen_internal
