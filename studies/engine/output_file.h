#pragma once

/// @file
/// Writing result files so that a failed run never leaves half-written output over a
/// good file: everything goes to a temporary file beside the target, renamed into place
/// only when complete.

#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

namespace ampc {

/// Calls `write` on a stream to a temporary file next to `path`, then renames it to
/// `path` (atomic on POSIX file systems). If `write` throws or the stream fails, the
/// temporary file is removed, `path` is left as it was, and the error propagates.
/// Parent directories are created.
/// @throws std::runtime_error when the file cannot be created or written.
void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(std::ostream&)>& write);

/// Checks that `path` can be written as a file: not a folder, its parent folder exists
/// and is writable. @throws InputError naming the path.
void CheckOutputFile(const std::filesystem::path& path);

/// A result folder written whole or not at all: its files go to a staging folder beside
/// `out` (`out.partial.PID`), which replaces `out` only when complete, so a new run never
/// mixes with an old one and a failed run leaves the old one in place. A folder that
/// holds anything but `names` is never replaced.
class OutputFolder {
 public:
  /// Checks `out` (absent, or a folder holding only entries named in `names`) and makes
  /// the staging folder. @throws InputError naming `out` when it cannot be used.
  OutputFolder(std::filesystem::path out, std::vector<std::string> names);
  /// Removes the staging folder unless Publish ran.
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  /// Where to write the files (the staging folder).
  const std::filesystem::path& staging() const { return staging_; }
  /// Replaces `out` by the staging folder. @throws std::runtime_error when it cannot.
  void Publish();

  /// Checks `out` as the constructor does, without making anything.
  static void Check(const std::filesystem::path& out,
                    const std::vector<std::string>& names);

 private:
  std::filesystem::path out_;
  std::filesystem::path staging_;
  std::vector<std::string> names_;
  bool published_ = false;
};

}  // namespace ampc
