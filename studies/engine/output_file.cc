#include "ampc/studies/engine/output_file.h"

#include <algorithm>
#include <fstream>
#include <stdexcept>
#include <string>

#include <fcntl.h>
#include <unistd.h>

#include "ampc/common/input_error.h"

namespace ampc {

void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(std::ostream&)>& write) {
  namespace fs = std::filesystem;
  if (path.has_parent_path()) fs::create_directories(path.parent_path());
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    // Caught here too, not only by CheckOutputFile: the rename would fail after the work.
    throw InputError(path.string(), "", "is a folder");
  }
  fs::path tmp = path;
  tmp += ".tmp." + std::to_string(::getpid());
  try {
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (!out) throw std::runtime_error("cannot create " + tmp.string());
      write(out);
      out.flush();
      if (!out) throw std::runtime_error("cannot write " + tmp.string());
    }
    fs::rename(tmp, path);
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

}  // namespace

void CheckOutputFile(const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (path.empty()) throw InputError("--out", "", "is empty");
  if (fs::is_directory(path, ec)) throw InputError(path.string(), "", "is a folder");
  const fs::path parent = path.has_parent_path() ? path.parent_path() : fs::path(".");
  if (!fs::is_directory(parent, ec)) {
    throw InputError(path.string(), "", "its parent folder does not exist");
  }
  if (!CanCreateIn(parent)) {
    throw InputError(path.string(), "", "its parent folder is not writable");
  }
}

void OutputFolder::Check(const std::filesystem::path& out_given,
                         const std::vector<std::string>& names) {
  namespace fs = std::filesystem;
  if (out_given.empty()) throw InputError("--out", "", "is empty");
  fs::path out = out_given;
  if (out.filename().empty()) out = out.parent_path();  // "dir/" is "dir"
  std::error_code ec;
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
  Check(out_, names_);
  staging_ = out_;
  staging_ += ".partial." + std::to_string(::getpid());
  fs::remove_all(staging_);
  fs::create_directories(staging_);
}

OutputFolder::~OutputFolder() {
  if (published_) return;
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
