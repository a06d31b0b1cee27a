#pragma once

/// @file
/// Writing result files so that a failed run never leaves half-written output over a
/// good file: everything goes to a temporary file beside the target, renamed into place
/// only when complete.

#include <filesystem>
#include <functional>
#include <ostream>

namespace ampc {

/// Calls `write` on a stream to a temporary file next to `path`, then renames it to
/// `path` (atomic on POSIX file systems). If `write` throws or the stream fails, the
/// temporary file is removed, `path` is left as it was, and the error propagates.
/// Parent directories are created.
/// @throws std::runtime_error when the file cannot be created or written.
void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(std::ostream&)>& write);

}  // namespace ampc
