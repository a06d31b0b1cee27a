// `ampc study identified` end to end on a short configuration: the experiment log, the
// four LPV files, the AMPC on each model, and the report.

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "ampc/core/systems/lpv_file.h"
#include "support/run_ampc.h"

namespace {

namespace fs = std::filesystem;

TEST(IdentifiedStudyTest, IdentifiesBothModelsAndRunsTheAmpcOnEach) {
  const fs::path dir = fs::path(testing::TempDir()) / "ampc_identified_study";
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    std::ofstream cfg(dir / "short.yaml");
    cfg << "scenario: {duration: 30, reference: [[0, 0], [5, 0.5]], payload: [[0, 0], "
           "[15, 0.2]]}\n";
  }
  const fs::path out = dir / "out";
  std::string log;
  ASSERT_EQ(ampc::testing::RunAmpcExe("study identified --quiet --config " +
                                          (dir / "short.yaml").string() +
                                          " --duration 40 --out " + out.string(),
                                      &log),
            0)
      << log;
  for (const char* f :
       {"experiment.csv", "lpv_analytic.yaml", "lpv_rigid.yaml", "lpv_greybox.yaml",
        "lpv_blackbox.yaml", "metrics.json", "report.md", "traces/ampc_greybox.csv",
        "validation_greybox.csv", "figures/validation_greybox.png",
        "figures/validation_blackbox.png", "order_scan.csv", "figures/order_scan.png",
        "traces/lqg_greybox.csv", "traces/fbl_greybox.csv"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  const ampc::LpvFile grey = ampc::ReadLpvFile((out / "lpv_greybox.yaml").string());
  ASSERT_EQ(grey.points.size(), 3u);
  EXPECT_TRUE(grey.HasContinuous());
  EXPECT_NEAR(grey.points[0].fit.at("equivalent_length"), 0.3902, 0.05 * 0.3902);
  const YAML::Node m = YAML::LoadFile((out / "metrics.json").string());
  for (const char* c : {"ampc_analytic", "ampc_greybox", "ampc_blackbox", "lqg_analytic",
                        "lqg_greybox", "fbl_analytic", "fbl_greybox"}) {
    ASSERT_TRUE(m["controllers"][c]) << c;
    EXPECT_FALSE(m["controllers"][c]["fell"].as<bool>()) << c;
  }
  std::ifstream report(out / "report.md");
  const std::string text((std::istreambuf_iterator<char>(report)),
                         std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("Unstable pole"), std::string::npos);
  EXPECT_NE(text.find("grey box (identified)"), std::string::npos);
  EXPECT_NE(text.find("](figures/validation_blackbox.png)"), std::string::npos);
  EXPECT_NE(text.find("](figures/order_scan.png)"), std::string::npos);
  EXPECT_NE(text.find("| FBL/LQG | grey box (identified) |"), std::string::npos);
  // The order scan has one row per order 1..4 with finite figures.
  std::ifstream scan(out / "order_scan.csv");
  std::string line;
  std::getline(scan, line);
  EXPECT_EQ(line.rfind("order,parameters,fit_percent,", 0), 0u) << line;
  int rows = 0;
  while (std::getline(scan, line)) {
    ++rows;
    EXPECT_EQ(line.rfind(std::to_string(rows) + ",", 0), 0u) << line;
    EXPECT_EQ(line.find("nan"), std::string::npos) << line;
  }
  EXPECT_EQ(rows, 4);
  // A folder holding something else is refused before any work, and left alone.
  const fs::path other = dir / "other";
  fs::create_directories(other);
  std::ofstream(other / "notes.txt") << "mine\n";
  EXPECT_EQ(ampc::testing::RunAmpcExe(
                "study identified --quiet --duration 40 --out " + other.string(), &log),
            2)
      << log;
  EXPECT_EQ(std::distance(fs::directory_iterator(other), fs::directory_iterator{}), 1);
}

}  // namespace
