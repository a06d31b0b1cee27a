#pragma once

/// @file
/// Writing result files so that a failed run never leaves half-written output over a
/// good file: everything goes to a temporary file beside the target, renamed into place
/// only when complete.

#include <filesystem>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

namespace ampc {

/// Calls `write` on a stream, then writes what it wrote to a temporary file next to
/// `path` (its name cut to fit NAME_MAX) and renames that to `path` (atomic on POSIX
/// file systems). Only an absent path or a regular file is replaced; a symbolic link to
/// a regular file is followed (its target is replaced, the link stays). If `write`
/// throws or the file cannot be written, the temporary file is removed, `path` is left
/// as it was, and the error propagates; a full disk says "no space left on device"
/// naming `path`. Parent directories are created.
/// @throws InputError when `path` is a folder, device, FIFO or socket or its name is too
///         long; std::runtime_error when the file cannot be created or written.
void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(std::ostream&)>& write);

/// Checks that `path` can be written as a file: absent or a regular file (a symbolic
/// link is followed; a folder, device, FIFO or socket is refused), its name within
/// NAME_MAX, its parent folder existing and writable, and not the same file as any of
/// `others` (the run's inputs and other outputs: same device and inode, or the same
/// path once resolved). @throws InputError naming the path.
void CheckOutputFile(const std::filesystem::path& path,
                     const std::vector<std::filesystem::path>& others = {});

/// Checks that no input in `inputs` lies in the output folder `out` (or is it), since
/// `out` is replaced whole. @throws InputError naming the input.
void CheckInputsOutsideFolder(const std::filesystem::path& out,
                              const std::vector<std::filesystem::path>& inputs);

/// Checks that the last component of `path` fits the NAME_MAX of its folder.
/// @throws InputError naming the path.
void CheckFileNameLength(const std::filesystem::path& path);

/// Whether `a` and `b` name the same file: the same device and inode when both exist,
/// else the same path once the existing part is resolved.
bool SameFile(const std::filesystem::path& a, const std::filesystem::path& b);

/// An exclusive lock on the output folder `out` for as long as it lives: a flock on
/// `out.lock` beside it (holding the PID of the run), removed when the last lock on it in
/// this process goes. A lock file a killed run left behind is taken over (its flock
/// went with the run). Locks on one folder nest within a process.
class FolderLock {
 public:
  /// Takes the lock. @throws InputError naming `out` when another run holds it (saying
  /// which PID) or the lock file cannot be made.
  explicit FolderLock(const std::filesystem::path& out);
  /// Releases the lock (the last one in this process removes the lock file).
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

  /// The lock file of the folder `out`: `out.lock` beside it.
  static std::filesystem::path LockFileOf(const std::filesystem::path& out);

 private:
  std::string key_;
};

/// A result folder written whole or not at all: its files go to a staging folder beside
/// `out` (`out.partial.PID`), which replaces `out` only when complete, so a new run never
/// mixes with an old one and a failed run leaves the old one in place. A folder that
/// holds anything but `names` is never replaced. The folder is locked (FolderLock) from
/// construction to destruction.
class OutputFolder {
 public:
  /// Locks `out`, checks it (absent, or a folder holding only entries named in `names`)
  /// and makes the staging folder. @throws InputError naming `out` when it cannot be
  /// used or another run holds it.
  OutputFolder(std::filesystem::path out, std::vector<std::string> names);
  /// Removes the staging folder unless Publish ran.
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  /// Where to write the files (the staging folder).
  const std::filesystem::path& staging() const { return staging_; }
  /// Replaces `out` by the staging folder. @throws std::runtime_error when it cannot.
  void Publish();

  /// Checks `out` as the constructor does (its name short enough for the staging and
  /// lock names beside it), without making or locking anything.
  static void Check(const std::filesystem::path& out,
                    const std::vector<std::string>& names);

 private:
  std::filesystem::path out_;
  std::unique_ptr<FolderLock> lock_;
  std::filesystem::path staging_;
  std::vector<std::string> names_;
  bool published_ = false;
};

}  // namespace ampc
