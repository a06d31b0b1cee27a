#include "ampc/studies/engine/output_file.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "ampc/common/input_error.h"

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

// A fresh scratch folder for one test.
std::filesystem::path Scratch(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("ampc_output_file_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

int Entries(const std::filesystem::path& dir) {
  int n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++n;
  return n;
}

TEST(OutputFileTest, AFifoOrFolderAsOutputIsRefusedAndStaysWhatItWas) {
  const auto dir = Scratch("special");
  const auto fifo = dir / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  std::filesystem::create_directory(dir / "folder");
  bool wrote = false;
  const auto write = [&wrote](std::ostream& out) {
    wrote = true;
    out << "x";
  };
  EXPECT_THROW(CheckOutputFile(fifo), InputError);
  EXPECT_THROW(WriteFileAtomically(fifo, write), InputError);
  EXPECT_THROW(CheckOutputFile(dir / "folder"), InputError);
  EXPECT_THROW(WriteFileAtomically(dir / "folder", write), InputError);
  EXPECT_FALSE(wrote);  // refused before the work
  EXPECT_TRUE(std::filesystem::is_fifo(fifo));
  EXPECT_EQ(Entries(dir), 2);
  std::filesystem::remove_all(dir);
}

TEST(OutputFileTest, ALongNameIsWrittenWithATemporaryNameThatFits) {
  const auto dir = Scratch("long");
  const auto file = dir / std::string(254, 'n');
  CheckOutputFile(file);
  WriteFileAtomically(file, [](std::ostream& out) { out << "long\n"; });
  EXPECT_EQ(ReadAll(file), "long\n");
  EXPECT_EQ(Entries(dir), 1);
  EXPECT_THROW(CheckOutputFile(dir / std::string(256, 'n')), InputError);
  EXPECT_THROW(OutputFolder::Check(dir / std::string(250, 'n'), {}), InputError);
  std::filesystem::remove_all(dir);
}

TEST(OutputFileTest, ALinkToAFileReplacesTheTargetAndKeepsTheLink) {
  const auto dir = Scratch("link");
  WriteFileAtomically(dir / "target.csv", [](std::ostream& out) { out << "old\n"; });
  std::filesystem::create_symlink("target.csv", dir / "link.csv");
  WriteFileAtomically(dir / "link.csv", [](std::ostream& out) { out << "new\n"; });
  EXPECT_TRUE(std::filesystem::is_symlink(dir / "link.csv"));
  EXPECT_EQ(ReadAll(dir / "target.csv"), "new\n");
  std::filesystem::create_symlink("nothing", dir / "dangling.csv");
  EXPECT_THROW(CheckOutputFile(dir / "dangling.csv"), InputError);
  EXPECT_EQ(Entries(dir), 3);
  std::filesystem::remove_all(dir);
}

TEST(OutputFileTest, AnOutputThatIsAnInputIsRefused) {
  const auto dir = Scratch("same");
  WriteFileAtomically(dir / "log.csv", [](std::ostream& out) { out << "t\n"; });
  std::filesystem::create_symlink("log.csv", dir / "alias.csv");
  EXPECT_TRUE(SameFile(dir / "log.csv", dir / "alias.csv"));
  EXPECT_TRUE(SameFile(dir / "new.yaml", dir / "." / "new.yaml"));  // neither exists
  EXPECT_FALSE(SameFile(dir / "log.csv", dir / "new.yaml"));
  EXPECT_THROW(CheckOutputFile(dir / "alias.csv", {dir / "log.csv"}), InputError);
  EXPECT_THROW(CheckOutputFile(dir / "m.yaml", {"", dir / "." / "m.yaml"}), InputError);
  EXPECT_NO_THROW(CheckOutputFile(dir / "m.yaml", {dir / "log.csv", ""}));
  EXPECT_THROW(CheckInputsOutsideFolder(dir, {dir / "log.csv"}), InputError);
  EXPECT_NO_THROW(
      CheckInputsOutsideFolder(dir / "out", {dir / "log.csv", dir / "outer"}));
  std::filesystem::remove_all(dir);
}

TEST(OutputFileTest, AFolderHeldByAnotherRunIsRefusedNamingItsPid) {
  const auto dir = Scratch("lock");
  const auto out = dir / "study";
  const auto lock_file = FolderLock::LockFileOf(out);
  EXPECT_EQ(lock_file, dir / "study.lock");
  {
    // Another run: its own open file description, locked (flock), with its PID.
    const int fd = ::open(lock_file.c_str(), O_RDWR | O_CREAT, 0644);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::write(fd, "4242\n", 5), 5);
    ASSERT_EQ(::flock(fd, LOCK_EX), 0);
    try {
      FolderLock lock(out);
      ADD_FAILURE() << "took a held lock";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("another ampc run (PID 4242"),
                std::string::npos)
          << e.what();
    }
    EXPECT_THROW(OutputFolder(out, {}), InputError);
    ::close(fd);  // that run ends (or is killed): its lock file stays behind
  }
  {
    FolderLock lock(out);    // taken over
    FolderLock nested(out);  // the same process nests
    EXPECT_EQ(ReadAll(lock_file), std::to_string(::getpid()) + "\n");
    OutputFolder folder(out, {});
    WriteFileAtomically(folder.staging() / "a.txt", [](std::ostream& o) { o << "a"; });
    folder.Publish();
  }
  EXPECT_FALSE(std::filesystem::exists(lock_file));
  EXPECT_EQ(ReadAll(out / "a.txt"), "a");
  EXPECT_EQ(Entries(dir), 1);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ampc
