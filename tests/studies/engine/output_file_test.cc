#include "ampc/studies/engine/output_file.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <gtest/gtest.h>

namespace ampc {
namespace {

std::string ReadAll(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(OutputFileTest, FailedWriteLeavesTheGoodFileAndNoTemporary) {
  const auto dir = std::filesystem::temp_directory_path() / "ampc_output_file_test";
  std::filesystem::remove_all(dir);
  const auto file = dir / "sub" / "result.csv";
  WriteFileAtomically(file, [](std::ostream& out) { out << "good\n"; });
  EXPECT_EQ(ReadAll(file), "good\n");
  EXPECT_THROW(WriteFileAtomically(file,
                                   [](std::ostream& out) {
                                     out << "half";
                                     throw std::runtime_error("fails midway");
                                   }),
               std::runtime_error);
  EXPECT_EQ(ReadAll(file), "good\n");
  int entries = 0;
  for ([[maybe_unused]] const auto& e :
       std::filesystem::directory_iterator(dir / "sub")) {
    ++entries;
  }
  EXPECT_EQ(entries, 1);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ampc
