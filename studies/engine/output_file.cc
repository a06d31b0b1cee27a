#include "ampc/studies/engine/output_file.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include "ampc/common/input_error.h"

namespace ampc {

namespace {

namespace fs = std::filesystem;

std::string Errno(int e) { return std::strerror(e); }

// The longest file name the folder `dir` takes (NAME_MAX; 255 when it cannot be asked).
std::size_t NameMax(const fs::path& dir) {
  const long n = ::pathconf(dir.empty() ? "." : dir.c_str(), _PC_NAME_MAX);
  return n > 0 ? static_cast<std::size_t>(n) : 255;
}

fs::path ParentOf(const fs::path& path) {
  return path.has_parent_path() ? path.parent_path() : fs::path(".");
}

// Refuses a `path` that exists and is not a regular file (a symbolic link is followed).
void CheckReplaceable(const fs::path& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    if (errno == ENOENT || errno == ENAMETOOLONG) return;  // (the length is checked)
    throw InputError(path.string(), "", "cannot be checked (" + Errno(errno) + ")");
  }
  if (S_ISLNK(st.st_mode) && ::stat(path.c_str(), &st) != 0) {
    throw InputError(
        path.string(), "",
        "is a symbolic link to nothing: not replaced (name the file itself)");
  }
  if (S_ISDIR(st.st_mode)) throw InputError(path.string(), "", "is a folder");
  if (!S_ISREG(st.st_mode)) {
    throw InputError(path.string(), "",
                     "is not a regular file (a device, FIFO or socket): not replaced");
  }
}

}  // namespace

void CheckFileNameLength(const std::filesystem::path& path) {
  const std::size_t max = NameMax(ParentOf(path));
  const std::size_t n = path.filename().string().size();
  if (n > max) {
    throw InputError(path.string(), "",
                     "its name is " + std::to_string(n) + " bytes long, more than the " +
                         std::to_string(max) + " bytes a file name may have");
  }
}

namespace {

// The temporary file beside `target`: NAME.tmp.PID, NAME cut so that it fits NAME_MAX.
fs::path TemporaryOf(const fs::path& target) {
  const std::string suffix = ".tmp." + std::to_string(::getpid());
  std::string name = target.filename().string();
  const std::size_t max = NameMax(ParentOf(target));
  if (name.size() + suffix.size() > max)
    name.resize(max > suffix.size() ? max - suffix.size() : 1);
  return ParentOf(target) / (name + suffix);
}

// Writes `text` to a new file `tmp`; a failure names `path` (the file the user asked
// for).
void WriteNewFile(const fs::path& tmp, const fs::path& path, const std::string& text) {
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw std::runtime_error(path.string() + ": cannot be created (" + Errno(errno) +
                             ")");
  }
  int error = 0;
  for (std::size_t done = 0; done < text.size() && error == 0;) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0)
      error = errno;
    else
      done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0 && error == 0) error = errno;
  if (error == ENOSPC || error == EDQUOT) {
    throw std::runtime_error(path.string() + ": no space left on device (not written)");
  }
  if (error != 0) {
    throw std::runtime_error(path.string() + ": cannot be written (" + Errno(error) +
                             ")");
  }
}

}  // namespace

void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(std::ostream&)>& write) {
  if (path.empty()) throw InputError("--out", "", "is empty");
  if (path.has_parent_path()) fs::create_directories(path.parent_path());
  // Caught here too, not only by CheckOutputFile: the rename would replace a device.
  CheckReplaceable(path);
  CheckFileNameLength(path);
  // A link to a regular file: its target is what is replaced; the link stays.
  const fs::path target = fs::is_symlink(path) ? fs::canonical(path) : path;
  std::ostringstream text;
  write(text);
  if (!text) throw std::runtime_error(path.string() + ": cannot be written");
  const fs::path tmp = TemporaryOf(target);
  try {
    WriteNewFile(tmp, path, text.str());
    CheckReplaceable(target);  // nothing else took its place meanwhile
    fs::rename(tmp, target);
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
}

namespace {

// Whether a file can be made in `dir`: a probe is created and removed at once (access()
// says yes to root on a read-only file system such as /sys).
bool CanCreateIn(const std::filesystem::path& dir) {
  std::filesystem::path probe = dir / ".ampc-probe.";
  probe += std::to_string(::getpid());
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) return false;
  ::close(fd);
  ::unlink(probe.c_str());
  return true;
}

// `p` resolved as far as it exists, for comparing paths.
fs::path Resolved(const fs::path& p) {
  std::error_code ec;
  fs::path r = fs::weakly_canonical(fs::absolute(p, ec), ec);
  return ec ? fs::absolute(p).lexically_normal() : r;
}

}  // namespace

bool SameFile(const std::filesystem::path& a, const std::filesystem::path& b) {
  if (a.empty() || b.empty()) return false;
  struct stat sa {
  }, sb{};
  if (::stat(a.c_str(), &sa) == 0 && ::stat(b.c_str(), &sb) == 0) {
    return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
  }
  return Resolved(a) == Resolved(b);
}

void CheckOutputFile(const std::filesystem::path& path,
                     const std::vector<std::filesystem::path>& others) {
  std::error_code ec;
  if (path.empty()) throw InputError("--out", "", "is empty");
  CheckReplaceable(path);
  const fs::path parent = ParentOf(path);
  if (!fs::is_directory(parent, ec)) {
    throw InputError(path.string(), "", "its parent folder does not exist");
  }
  CheckFileNameLength(path);
  if (!CanCreateIn(parent)) {
    throw InputError(path.string(), "", "its parent folder is not writable");
  }
  for (const fs::path& other : others) {
    if (SameFile(path, other)) {
      throw InputError(path.string(), "",
                       "is the same file as " + other.string() +
                           ", an input or another output of this run: not overwritten "
                           "(choose another name)");
    }
  }
}

void CheckInputsOutsideFolder(const std::filesystem::path& out,
                              const std::vector<std::filesystem::path>& inputs) {
  if (out.empty()) return;
  const fs::path folder = Resolved(out);
  for (const fs::path& input : inputs) {
    if (input.empty()) continue;
    const fs::path in = Resolved(input);
    const auto [end, _] =
        std::mismatch(folder.begin(), folder.end(), in.begin(), in.end());
    if (end == folder.end()) {
      throw InputError(input.string(), "",
                       "lies in the output folder " + out.string() +
                           ", which this run replaces: not overwritten (choose another "
                           "folder)");
    }
  }
}

// --- FolderLock
// --------------------------------------------------------------------------

namespace {

struct HeldLock {
  int fd = -1;
  int count = 0;
  fs::path file;
};

std::mutex& LockMutex() {
  static std::mutex m;
  return m;
}

std::map<std::string, HeldLock>& HeldLocks() {
  static std::map<std::string, HeldLock> locks;
  return locks;
}

// "out" without a trailing slash, absolute.
fs::path FolderPath(const fs::path& out) {
  fs::path p = fs::absolute(out).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p;
}

}  // namespace

std::filesystem::path FolderLock::LockFileOf(const std::filesystem::path& out) {
  fs::path p = FolderPath(out);
  p += ".lock";
  return p;
}

FolderLock::FolderLock(const std::filesystem::path& out) {
  if (out.empty()) throw InputError("--out", "", "is empty");
  const fs::path file = LockFileOf(out);
  key_ = Resolved(file).string();
  const std::lock_guard<std::mutex> guard(LockMutex());
  auto it = HeldLocks().find(key_);
  if (it != HeldLocks().end()) {
    ++it->second.count;
    return;
  }
  const std::string name = out.string();
  CheckFileNameLength(file);
  for (int attempt = 0;; ++attempt) {
    const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd < 0) {
      throw InputError(name, "",
                       errno == ENOENT ? "its parent folder does not exist"
                                       : "cannot be locked (" + file.filename().string() +
                                             ": " + Errno(errno) + ")");
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
      ::close(fd);
      throw InputError(
          name, "",
          "cannot be locked (" + file.filename().string() + " is not a regular file)");
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int e = errno;
      char buffer[32] = {};
      const ssize_t n = ::pread(fd, buffer, sizeof buffer - 1, 0);
      ::close(fd);
      if (e != EWOULDBLOCK) {
        throw InputError(name, "", "cannot be locked (" + Errno(e) + ")");
      }
      std::string pid = n > 0 ? std::string(buffer, static_cast<std::size_t>(n)) : "";
      pid = pid.substr(0, pid.find_first_not_of("0123456789"));
      throw InputError(name, "",
                       "is in use by another ampc run (" +
                           (pid.empty() ? std::string() : "PID " + pid + ", ") +
                           "holding " + file.filename().string() +
                           "): wait for it to end, or choose another folder");
    }
    // The file may have been removed (by the run that held it) between open and flock:
    // the lock is good only on the file that is still there.
    struct stat now {};
    if (::stat(file.c_str(), &now) != 0 || now.st_dev != st.st_dev ||
        now.st_ino != st.st_ino) {
      ::close(fd);
      if (attempt < 100) continue;
      throw InputError(name, "", "cannot be locked (its lock file keeps changing)");
    }
    const std::string pid = std::to_string(::getpid()) + "\n";
    if (::ftruncate(fd, 0) != 0 ||
        ::pwrite(fd, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
      // The lock holds without the PID; a second run just cannot say who holds it.
    }
    HeldLocks()[key_] = HeldLock{fd, 1, file};
    return;
  }
}

FolderLock::~FolderLock() {
  const std::lock_guard<std::mutex> guard(LockMutex());
  auto it = HeldLocks().find(key_);
  if (it == HeldLocks().end() || --it->second.count > 0) return;
  ::unlink(it->second.file.c_str());  // before the close: see the check after flock
  ::close(it->second.fd);
  HeldLocks().erase(it);
}

void OutputFolder::Check(const std::filesystem::path& out_given,
                         const std::vector<std::string>& names) {
  namespace fs = std::filesystem;
  if (out_given.empty()) throw InputError("--out", "", "is empty");
  fs::path out = out_given;
  if (out.filename().empty()) out = out.parent_path();  // "dir/" is "dir"
  std::error_code ec;
  {
    // out.partial.PID and out.old.PID go beside it (out.lock is shorter).
    fs::path longest = out;
    longest += ".partial." + std::to_string(::getpid());
    try {
      CheckFileNameLength(longest);
    } catch (const InputError&) {
      throw InputError(out.string(), "",
                       "its name is too long: " + longest.filename().string() +
                           " beside it would exceed the " +
                           std::to_string(NameMax(ParentOf(out))) +
                           " bytes a file name may have");
    }
  }
  const fs::file_status st = fs::status(out, ec);
  if (!fs::exists(st)) {
    const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
    if (!fs::is_directory(parent, ec)) {
      throw InputError(out.string(), "", "its parent folder does not exist");
    }
    if (!CanCreateIn(parent)) {
      throw InputError(out.string(), "", "its parent folder is not writable");
    }
    return;
  }
  if (!fs::is_directory(st))
    throw InputError(out.string(), "", "exists and is not a folder");
  for (const fs::directory_entry& e : fs::directory_iterator(out, ec)) {
    const std::string name = e.path().filename().string();
    if (std::find(names.begin(), names.end(), name) == names.end()) {
      throw InputError(out.string(), "",
                       "holds '" + name +
                           "', which this command does not write: not replaced (choose "
                           "an empty or new folder)");
    }
  }
  if (ec) throw InputError(out.string(), "", "cannot be read (" + ec.message() + ")");
  // Replacing `out` takes a new entry beside it.
  const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
  if (::access(out.c_str(), W_OK) != 0 || !CanCreateIn(parent)) {
    throw InputError(out.string(), "", "is not writable (or its parent folder is not)");
  }
}

OutputFolder::OutputFolder(std::filesystem::path out, std::vector<std::string> names)
    : out_(std::move(out)), names_(std::move(names)) {
  namespace fs = std::filesystem;
  out_ = fs::absolute(out_).lexically_normal();
  if (out_.filename().empty()) out_ = out_.parent_path();  // "dir/" is "dir"
  Check(out_, names_);  // before the lock: a missing parent is said as such
  lock_ = std::make_unique<FolderLock>(out_);
  Check(out_, names_);  // what the folder holds, now that no other run changes it
  staging_ = out_;
  staging_ += ".partial." + std::to_string(::getpid());
  fs::remove_all(staging_);
  fs::create_directories(staging_);
}

OutputFolder::~OutputFolder() {
  if (published_ || staging_.empty()) return;
  std::error_code ignored;
  std::filesystem::remove_all(staging_, ignored);
}

void OutputFolder::Publish() {
  namespace fs = std::filesystem;
  Check(out_, names_);  // nothing foreign appeared meanwhile
  fs::path old = out_;
  old += ".old." + std::to_string(::getpid());
  const bool had_old = fs::exists(out_);
  if (had_old) fs::rename(out_, old);
  try {
    fs::rename(staging_, out_);
  } catch (...) {
    if (had_old) fs::rename(old, out_);
    throw;
  }
  published_ = true;
  if (had_old) fs::remove_all(old);
}

}  // namespace ampc
