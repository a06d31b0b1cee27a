// libFuzzer target: the QP `.mat` reader (`qp-bench --suite`). matio reads files only,
// so each input goes to a file of this process first. Hostile sizes in a header must be
// refused before they are allocated: libFuzzer's -malloc_limit_mb catches any that is
// not.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include "ampc/common/input_error.h"
#include "ampc/solvers/qp/qp_mat_file.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path path =
      std::filesystem::temp_directory_path() /
      ("ampc_qp_mat_fuzzer." + std::to_string(::getpid()) + ".mat");
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return 0;
  const bool written = std::fwrite(data, 1, size, f) == size;
  std::fclose(f);
  if (!written) return 0;
  const int r = ampc::fuzz::Exercise([&] { (void)ampc::ReadQpMatFile(path); });
  std::filesystem::remove(path);
  return r;
}
