// The runtime's C sources compile on their own as strict C99 with the host's cc
// (-std=c99 -Wall -Wextra -Werror -pedantic, in double and in float), and the objects
// need nothing from outside but libm: their undefined symbols (nm -u) are checked
// against libm's names (no malloc, free, printf, ...).

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>

#include "run_command.h"

namespace {

namespace fs = std::filesystem;

const fs::path kRuntime = fs::path(AMPC_TEST_DATA_DIR) / ".." / "codegen" / "runtime";
const fs::path kConfig = fs::path(AMPC_TEST_DATA_DIR) / "codegen" / "paper";

using ampc::testing::RunCommand;

// libm's functions the runtime may call (tgmath.h picks the f-suffixed ones in float).
const std::set<std::string> kLibm = {"sqrt", "sqrtf", "hypot", "hypotf", "fabs", "fabsf"};
// What GCC may emit calls to for plain loops at -O2 (its freestanding contract: memcpy,
// memmove, memset, memcmp), unless -fno-tree-loop-distribute-patterns.
const std::set<std::string> kGccRuntime = {"memcpy", "memmove", "memset", "memcmp"};

// The undefined symbols of the runtime's two objects linked together (ld -r).
std::set<std::string> UndefinedSymbols(const fs::path& dir, const std::string& flags) {
  std::string log;
  std::string objects;
  for (const char* source : {"ampc_mpc", "ampc_qp_dense"}) {
    const fs::path object = dir / (std::string(source) + ".o");
    const std::string cc = "cc -std=c99 -Wall -Wextra -Werror -pedantic " + flags +
                           " -I" + kRuntime.string() + " -I" + kConfig.string() + " -c " +
                           (kRuntime / (std::string(source) + ".c")).string() + " -o " +
                           object.string();
    EXPECT_EQ(RunCommand(cc, &log), 0) << cc << "\n" << log;
    EXPECT_EQ(log, "") << cc;  // not even a note
    objects += " " + object.string();
  }
  const fs::path both = dir / "runtime.o";
  EXPECT_EQ(RunCommand("ld -r" + objects + " -o " + both.string(), &log), 0) << log;
  std::string listing;
  EXPECT_EQ(RunCommand("nm -u " + both.string(), &listing), 0) << listing;
  std::set<std::string> names;
  std::istringstream lines(listing);
  std::string kind, name;
  while (lines >> kind >> name) names.insert(name);
  return names;
}

TEST(RuntimeBuildTest, CompilesAsStrictC99AndNeedsOnlyLibm) {
  const fs::path dir =
      fs::temp_directory_path() / ("ampc_runtime_build_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  for (const std::string precision : {"", " -DAMPC_REAL=float"}) {
    for (const std::string opt : {"-O0", "-O2"}) {
      // Loop distribution off: libm only.
      for (const std::string& name : UndefinedSymbols(
               dir, opt + " -fno-tree-loop-distribute-patterns" + precision)) {
        EXPECT_EQ(kLibm.count(name), 1u) << opt << precision << " needs " << name;
      }
      // GCC's defaults: libm and what GCC's own code generation may call.
      for (const std::string& name : UndefinedSymbols(dir, opt + precision)) {
        EXPECT_EQ(kLibm.count(name) + kGccRuntime.count(name), 1u)
            << opt << precision << " needs " << name;
      }
    }
  }
  fs::remove_all(dir);
}

// No recursion: the call graph GCC reports at -O0 (-fcallgraph-info, every call kept, the
// static functions included) has no cycle.
TEST(RuntimeBuildTest, CallGraphHasNoCycle) {
  const fs::path dir = fs::temp_directory_path() /
                       ("ampc_runtime_callgraph_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::map<std::string, std::vector<std::string>> calls;
  int edges = 0;
  for (const char* source : {"ampc_mpc", "ampc_qp_dense"}) {
    std::string log;
    const std::string cc = "cc -std=c99 -O0 -fcallgraph-info -I" + kRuntime.string() +
                           " -I" + kConfig.string() + " -c " +
                           (kRuntime / (std::string(source) + ".c")).string() + " -o " +
                           (dir / (std::string(source) + ".o")).string();
    ASSERT_EQ(RunCommand(cc, &log), 0) << cc << "\n" << log;
    std::ifstream ci(dir / (std::string(source) + ".ci"));
    ASSERT_TRUE(ci.good()) << "no call graph for " << source;
    std::string line;
    while (std::getline(ci, line)) {
      // edge: { sourcename: "a" targetname: "b" label: "..." }
      const auto field = [&line](const std::string& key) {
        const std::size_t at = line.find(key + ": \"");
        if (at == std::string::npos) return std::string();
        const std::size_t from = at + key.size() + 3;
        return line.substr(from, line.find('"', from) - from);
      };
      if (line.rfind("edge:", 0) != 0) continue;
      // A static function is "FILE:name": the same name in either file is one node.
      const auto node = [](std::string n) { return n.substr(n.rfind(':') + 1); };
      calls[node(field("sourcename"))].push_back(node(field("targetname")));
      ++edges;
    }
  }
  EXPECT_GT(edges, 20);
  std::map<std::string, int> state;  // 0 new, 1 on the path, 2 done
  std::vector<std::string> path;
  std::function<bool(const std::string&)> cycle = [&](const std::string& f) {
    if (state[f] == 1) return true;
    if (state[f] == 2) return false;
    state[f] = 1;
    path.push_back(f);
    for (const std::string& g : calls[f]) {
      if (cycle(g)) return true;
    }
    path.pop_back();
    state[f] = 2;
    return false;
  };
  for (const auto& [f, unused] : calls) {
    std::string where;
    if (cycle(f)) {
      for (const std::string& p : path) where += p + " -> ";
    }
    EXPECT_EQ(where, "") << "recursion";
  }
  fs::remove_all(dir);
}

}  // namespace
