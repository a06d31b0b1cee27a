#pragma once

/// @file
/// Reading a user's input file safely: only a regular file is opened (a FIFO, device,
/// socket or folder named as an input is refused at once, never waited on or read
/// forever), and no more than a stated size is read.

#include <cstddef>
#include <filesystem>
#include <string>

namespace ampc {

/// The largest input file the toolkit reads whole (configurations, logs, models).
inline constexpr std::size_t kMaxInputFileBytes = std::size_t{256} << 20;  // 256 MiB

/// Checks that `path` names an existing regular file (following symbolic links) of at
/// most `max_bytes` bytes, without opening anything that could block.
/// @throws InputError naming `path`: missing, not a regular file, or too large.
void CheckInputFile(const std::filesystem::path& path,
                    std::size_t max_bytes = kMaxInputFileBytes);

/// The whole content of the regular file `path` (CheckInputFile first; the read itself
/// also stops at `max_bytes`, so a file that grows while read is refused too).
/// @throws InputError naming `path` when it cannot be read.
std::string ReadInputFile(const std::filesystem::path& path,
                          std::size_t max_bytes = kMaxInputFileBytes);

}  // namespace ampc
