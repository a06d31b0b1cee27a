#include "ampc/common/input_file.h"

#include <cerrno>
#include <cstring>
#include <string>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "ampc/common/input_error.h"

namespace ampc {

namespace {

std::string MiB(std::size_t bytes) { return std::to_string(bytes >> 20) + " MiB"; }

// The problem with the file `st` describes, or "" for a regular file within the cap.
std::string Problem(const struct stat& st, std::size_t max_bytes) {
  if (S_ISDIR(st.st_mode)) return "is a folder, not a file";
  if (!S_ISREG(st.st_mode)) {
    return "is not a regular file (a device, FIFO or socket): not read";
  }
  if (static_cast<unsigned long long>(st.st_size) > max_bytes) {
    return "is larger than " + MiB(max_bytes) + ": not read";
  }
  return "";
}

}  // namespace

void CheckInputFile(const std::filesystem::path& path, std::size_t max_bytes) {
  if (path.empty()) throw InputError("", "", "an input file name is empty");
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    throw InputError(path.string(), "",
                     errno == ENOENT
                         ? "does not exist"
                         : "cannot be read (" + std::string(std::strerror(errno)) + ")");
  }
  const std::string problem = Problem(st, max_bytes);
  if (!problem.empty()) throw InputError(path.string(), "", problem);
}

std::string ReadInputFile(const std::filesystem::path& path, std::size_t max_bytes) {
  CheckInputFile(path, max_bytes);
  // O_NONBLOCK: a FIFO swapped in after the check does not block the open.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) {
    throw InputError(path.string(), "",
                     "cannot be read (" + std::string(std::strerror(errno)) + ")");
  }
  struct stat st {};
  std::string problem = ::fstat(fd, &st) != 0 ? "cannot be read" : Problem(st, max_bytes);
  std::string text;
  if (problem.empty()) {
    char buffer[1 << 16];
    for (;;) {
      const ssize_t got = ::read(fd, buffer, sizeof buffer);
      if (got < 0 && errno == EINTR) continue;
      if (got < 0) {
        problem = "cannot be read (" + std::string(std::strerror(errno)) + ")";
        break;
      }
      if (got == 0) break;
      if (text.size() + static_cast<std::size_t>(got) > max_bytes) {
        problem = "is larger than " + MiB(max_bytes) + ": not read";
        break;
      }
      text.append(buffer, static_cast<std::size_t>(got));
    }
  }
  ::close(fd);
  if (!problem.empty()) throw InputError(path.string(), "", problem);
  return text;
}

}  // namespace ampc
