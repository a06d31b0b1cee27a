// `ampc identify` end to end: a small generated log in, the LPV model file out.

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>
#include "support/run_ampc.h"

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

// Copies `from` to `to` with a line-by-line edit (row 0 is the header).
void EditLog(const fs::path& from, const fs::path& to,
             const std::function<std::string(int, const std::string&)>& edit) {
  std::ifstream in(from);
  std::ofstream out(to);
  std::string line;
  for (int row = 0; std::getline(in, line); ++row) out << edit(row, line) << "\n";
}

// The cell of column `col` replaced on data row `row`.
std::string ReplaceCell(const std::string& line, int col, const std::string& value) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
  cells[static_cast<std::size_t>(col)] = value;
  std::string out;
  for (std::size_t i = 0; i < cells.size(); ++i) out += (i ? "," : "") + cells[i];
  return out;
}

TEST(IdentifyCliTest, BadLogsExitTwoWithTheReasonAndWriteNothing) {
  const fs::path dir = fs::path(testing::TempDir()) / "ampc_identify_bad";
  fs::create_directories(dir);
  WriteLog(dir / "log.csv");
  const std::string never = (dir / "never.yaml").string();
  fs::remove(never);
  const auto run = [&](const fs::path& log, const std::string& extra, std::string* out) {
    return RunAmpc("identify --log " + log.string() + " " + extra + " --out " + never,
                   out);
  };
  std::string out;
  // Non-uniform time.
  EditLog(dir / "log.csv", dir / "time.csv", [](int row, const std::string& l) {
    return row == 50 ? ReplaceCell(l, 0, "0.495") : l;
  });
  EXPECT_EQ(run(dir / "time.csv", "", &out), 2) << out;
  EXPECT_NE(out.find("non-uniform"), std::string::npos) << out;
  // NaN in a used column.
  EditLog(dir / "log.csv", dir / "nan.csv", [](int row, const std::string& l) {
    return row == 30 ? ReplaceCell(l, 4, "nan") : l;
  });
  EXPECT_EQ(run(dir / "nan.csv", "", &out), 2) << out;
  EXPECT_NE(out.find("u: 'nan' is not a finite number at row 30"), std::string::npos)
      << out;
  // A segment too short to fit.
  EXPECT_EQ(run(dir / "log.csv", "--min-segment 500", &out), 2) << out;
  EXPECT_NE(out.find("at least 500 samples"), std::string::npos) << out;
  // An excitation too weak: the input never moves.
  EditLog(dir / "log.csv", dir / "flat.csv", [](int row, const std::string& l) {
    return row == 0 ? l : ReplaceCell(l, 4, "0.5");
  });
  EXPECT_EQ(run(dir / "flat.csv", "", &out), 2) << out;
  EXPECT_NE(out.find("too weak"), std::string::npos) << out;
  // The grey box needs two outputs.
  EXPECT_EQ(run(dir / "log.csv", "--model greybox --output theta_cog", &out), 2) << out;
  EXPECT_NE(out.find("two"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(never));
}

TEST(IdentifyCliTest, ALogWithOnePayloadGivesAOnePointModelSaidPlainly) {
  const fs::path dir = fs::path(testing::TempDir()) / "ampc_identify_one";
  fs::create_directories(dir);
  WriteLog(dir / "log.csv");
  EditLog(dir / "log.csv", dir / "one.csv", [](int row, const std::string& l) {
    return row == 0 ? l : ReplaceCell(l, 3, "0");
  });
  std::string out;
  ASSERT_EQ(RunAmpc("identify --log " + (dir / "one.csv").string() + " --out " +
                        (dir / "one.yaml").string(),
                    &out),
            0)
      << out;
  EXPECT_NE(out.find("one-point model"), std::string::npos) << out;
  EXPECT_EQ(YAML::LoadFile((dir / "one.yaml").string())["points"].size(), 1u);
}

// The rigid plant in a stabilised loop with a PRBS torque, the payload stepped through
// 0, 0.1, 0.2 kg with sensor noise; both identifications, validated on held-out data.
TEST(IdentifyCliTest, GreyAndBlackBoxFromAnExcitedClosedLoopLog) {
  const fs::path dir = fs::path(testing::TempDir()) / "ampc_identify_rigid";
  fs::create_directories(dir);
  const std::string log = (dir / "log.csv").string();
  std::string out;
  ASSERT_EQ(RunAmpc("simulate --plant rigid --controller lqg_lqg --duration 90 "
                    "--payload-steps 0,0.1,0.2 --excitation prbs --amplitude 2 --quiet "
                    "--out " +
                        log,
                    &out),
            0)
      << out;
  const std::string grey = (dir / "grey.yaml").string();
  ASSERT_EQ(RunAmpc("identify --log " + log +
                        " --model greybox --output x_meas,theta_meas --out " + grey,
                    &out),
            0)
      << out;
  EXPECT_NE(out.find("equivalent_length"), std::string::npos) << out;
  EXPECT_NE(out.find("Validation on held-out data"), std::string::npos) << out;
  const YAML::Node g = YAML::LoadFile(grey);
  ASSERT_EQ(g["points"].size(), 3u);
  // docs/plant.md at ρ = 0.2 kg: (I_cog + m l²)/(m l) = 0.390 m; m l/(M_e + m) =
  // 2.8 · 0.24431 / 21.8 = 0.03138 m.
  const YAML::Node f0 = g["points"][0]["fit"];
  EXPECT_NEAR(f0["equivalent_length"].as<double>(), 0.3902, 0.05 * 0.3902);
  EXPECT_NEAR(f0["coupling"].as<double>(), 0.03138, 0.05 * 0.03138);
  EXPECT_GT(f0["theta_meas.validation.one_step_fit"].as<double>(), 50.0);
  EXPECT_TRUE(g["points"][0]["continuous"]);
  const std::string black = (dir / "black.yaml").string();
  ASSERT_EQ(RunAmpc("identify --log " + log +
                        " --output theta_meas --order-scan 3 --out " + black,
                    &out),
            0)
      << out;
  EXPECT_NE(out.find("Order selection"), std::string::npos) << out;
  EXPECT_TRUE(
      YAML::LoadFile(black)["points"][2]["fit"]["theta_meas.validation.k_step_fit"]);
}

}  // namespace
