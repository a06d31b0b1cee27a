#pragma once

// Shared by the fuzz targets: the input as text, and the rule every loader is held to.

#include <cstddef>
#include <cstdint>
#include <string>

#include "ampc/common/input_error.h"

namespace ampc::fuzz {

/// The fuzzer's bytes as a string (may hold NULs and invalid UTF-8).
inline std::string Text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

/// Runs `load` on one input. A loader either returns or throws InputError (the `ampc`
/// command's exit 2 with one line); any other exception escapes, and libFuzzer reports
/// it as a crash, as it does sanitizer findings, timeouts and huge allocations.
template <typename Load>
int Exercise(Load load) {
  try {
    load();
  } catch (const InputError&) {
  }
  return 0;
}

}  // namespace ampc::fuzz
