#include "ampc/common/input_file.h"

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include "ampc/common/input_error.h"

namespace ampc {
namespace {

namespace fs = std::filesystem;

class InputFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ampc-input-file-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // The problem ReadInputFile reports for `path`, or "" when it reads.
  static std::string ProblemReading(const fs::path& path, std::size_t cap) {
    try {
      ReadInputFile(path, cap);
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), path.string());
      return e.problem();
    }
    return "";
  }

  fs::path dir_;
};

TEST_F(InputFileTest, ReadsARegularFileWhole) {
  const std::string text = std::string("a\0b\n", 4) + std::string(200000, 'x');
  std::ofstream(dir_ / "f", std::ios::binary) << text;
  EXPECT_EQ(ReadInputFile(dir_ / "f"), text);
  EXPECT_EQ(ReadInputFile(dir_ / "f", text.size()), text);  // the cap is inclusive
}

TEST_F(InputFileTest, RefusesAFileOverTheCap) {
  std::ofstream(dir_ / "f") << std::string(1001, 'x');
  EXPECT_NE(ProblemReading(dir_ / "f", 1000).find("larger than"), std::string::npos);
  EXPECT_THROW(CheckInputFile(dir_ / "f", 1000), InputError);
}

TEST_F(InputFileTest, RefusesAFifoWithoutWaitingOnIt) {
  ASSERT_EQ(::mkfifo((dir_ / "fifo").c_str(), 0600), 0);
  // Nobody writes the FIFO: an open for reading that blocked would hang this test.
  EXPECT_NE(ProblemReading(dir_ / "fifo", kMaxInputFileBytes).find("not a regular file"),
            std::string::npos);
}

TEST_F(InputFileTest, RefusesDevicesFoldersAndMissingFiles) {
  EXPECT_NE(ProblemReading("/dev/zero", kMaxInputFileBytes).find("not a regular file"),
            std::string::npos);
  EXPECT_NE(ProblemReading(dir_, kMaxInputFileBytes).find("folder"), std::string::npos);
  EXPECT_EQ(ProblemReading(dir_ / "none", kMaxInputFileBytes), "does not exist");
}

}  // namespace
}  // namespace ampc
