// `ampc identify` end to end: a small generated log in, the LPV model file out.

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>
#include "run_ampc.h"

namespace {

namespace fs = std::filesystem;

constexpr auto RunAmpc = ampc::testing::RunAmpcExe;

// Writes a trace-like log: y_k = 1.8 y_{k-1} − 0.85 y_{k-2} + 0.5 u_{k-1} + 0.3 u_{k-2}
// for 2 s with payload 0, then (a heavier model) 2 s with payload 0.2 kg.
void WriteLog(const fs::path& path) {
  std::mt19937 rng(1);
  std::normal_distribution<double> d(0.0, 1.0);
  std::ofstream f(path);
  f << "t,x,theta_cog,payload,u,qp_status\n";
  double y1 = 0, y2 = 0, u1 = 0, u2 = 0;
  for (int k = 0; k < 400; ++k) {
    const bool heavy = k >= 200;
    const double y = heavy ? 1.7 * y1 - 0.80 * y2 + 0.4 * u1 + 0.2 * u2
                           : 1.8 * y1 - 0.85 * y2 + 0.5 * u1 + 0.3 * u2;
    const double u = d(rng);
    char line[200];
    std::snprintf(line, sizeof line, "%.2f,0,%.17g,%g,%.17g,solved\n", 0.01 * k, y,
                  heavy ? 0.2 : 0.0, u);
    f << line;
    y2 = y1;
    y1 = y;
    u2 = u1;
    u1 = u;
  }
}

TEST(IdentifyCliTest, WritesTheLpvModelFileAndAReport) {
  const fs::path dir = fs::path(testing::TempDir()) / "ampc_identify_cli";
  fs::create_directories(dir);
  WriteLog(dir / "log.csv");
  fs::remove(dir / "model.yaml");
  std::string out;
  const int status = RunAmpc("identify --log " + (dir / "log.csv").string() +
                                 " --rho-grid 0.2,0.3,0.4 --order 2 --out " +
                                 (dir / "model.yaml").string(),
                             &out);
  ASSERT_EQ(status, 0) << out;
  EXPECT_NE(out.find("rho = 0.2 kg: identified"), std::string::npos) << out;
  EXPECT_NE(out.find("rho = 0.3 kg: interpolated"), std::string::npos) << out;
  EXPECT_NE(out.find("fit"), std::string::npos) << out;
  ASSERT_TRUE(fs::exists(dir / "model.yaml"));
  const YAML::Node doc = YAML::LoadFile((dir / "model.yaml").string());
  ASSERT_EQ(doc["points"].size(), 3u);
  EXPECT_DOUBLE_EQ(doc["ts"].as<double>(), 0.01);
  // ρ = m₃ + payload: the heavy model at 0.4 kg, exactly (noise-free data).
  const YAML::Node A = doc["points"][2]["discrete"]["A"];
  EXPECT_NEAR(A[0][0].as<double>(), 1.7, 1e-6);
  EXPECT_NEAR(A[1][0].as<double>(), -0.80, 1e-6);
  EXPECT_NEAR(doc["points"][0]["discrete"]["B"][1][0].as<double>(), 0.3, 1e-6);
}

TEST(IdentifyCliTest, BadLogExitsTwoNamingFileAndColumn) {
  const fs::path dir = fs::path(testing::TempDir()) / "ampc_identify_cli";
  fs::create_directories(dir);
  {
    std::ofstream f(dir / "bad.csv");
    f << "t,u,payload\n0,1,0\n0.01,1,0\n0.02,1,0\n";
  }
  std::string out;
  EXPECT_EQ(RunAmpc("identify --log " + (dir / "bad.csv").string() + " --out " +
                        (dir / "never.yaml").string(),
                    &out),
            2);
  EXPECT_NE(out.find("bad.csv"), std::string::npos) << out;
  EXPECT_NE(out.find("theta_cog"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir / "never.yaml"));
  // A grid value outside the log's range is bad input too.
  WriteLog(dir / "log.csv");
  EXPECT_EQ(RunAmpc("identify --log " + (dir / "log.csv").string() +
                        " --rho-grid 0.2,0.9 --out " + (dir / "never.yaml").string(),
                    &out),
            2)
      << out;
  EXPECT_NE(out.find("outside"), std::string::npos) << out;
}

}  // namespace
