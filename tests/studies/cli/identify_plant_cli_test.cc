// `ampc identify --plant quadruple_tank` on a log of the quadruple_tank row (Johansson
// 2000) simulated around its equilibrium with PRBS on both pumps: the discrete poles of
// the model file, as continuous poles log(z)/Ts, within 5 % of the eigenvalues of the
// row's linearization; the columns by the row's names, errors naming file and column.

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>
#include "ampc/models/plants/plant.h"
#include "ampc/models/plants/plant_simulation.h"
#include "ampc/studies/experiments/excitation.h"
#include "support/run_ampc.h"

namespace {

namespace fs = std::filesystem;

constexpr auto RunAmpc = ampc::testing::RunAmpcExe;
constexpr double kTs = 1.0;

// Writes t, v1, v2, h1, h2 and (if `gamma_column`) the constant gamma1: `n` samples of
// the minimum-phase row, a PRBS of ±0.15 V on each pump (seeds 1, 2; clock about 13 s)
// around the equilibrium's 3 V, level noise 0.01 cm (seed 5).
void WriteTankLog(const fs::path& path, int n, bool gamma_column) {
  const auto plant = ampc::GetPlant("quadruple_tank", "minimum_phase", "plant");
  const Eigen::VectorXd p = plant->DefaultParameters();
  const auto [x0, u0] = plant->Equilibrium(p);
  ampc::ExcitationSettings e;
  e.kind = ampc::ExcitationKind::kPrbs;
  e.amplitude = 0.15;
  e.f_low = 1e-3;
  e.f_high = 0.03;
  std::vector<Eigen::VectorXd> v(2);
  for (int j = 0; j < 2; ++j) {
    e.seed = static_cast<std::uint64_t>(j + 1);
    v[static_cast<std::size_t>(j)] = ampc::ExcitationSignal(e, n, kTs);
  }
  std::vector<Eigen::VectorXd> u(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    u[static_cast<std::size_t>(k)] = u0 + Eigen::Vector2d(v[0](k), v[1](k));
  }
  const std::vector<Eigen::VectorXd> x = ampc::SimulatePlant(*plant, x0, u, p, kTs, 0.1);
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::ofstream f(path);
  f << "t,v1,v2,h1,h2" << (gamma_column ? ",gamma1" : "") << "\n";
  for (int k = 0; k < n; ++k) {
    const Eigen::VectorXd y = plant->Outputs(x[static_cast<std::size_t>(k)], p);
    const Eigen::VectorXd& uk = u[static_cast<std::size_t>(k)];
    char line[200];
    std::snprintf(line, sizeof line, "%g,%.9g,%.9g,%.9g,%.9g", k * kTs, uk(0), uk(1),
                  y(0) + noise(rng), y(1) + noise(rng));
    f << line << (gamma_column ? ",0.7" : "") << "\n";
  }
}

// The continuous poles log(z)/Ts of the model file's only point.
std::vector<std::complex<double>> IdentifiedPoles(const YAML::Node& doc) {
  const YAML::Node A = doc["points"][0]["discrete"]["A"];
  Eigen::MatrixXd a(A.size(), A.size());
  for (std::size_t i = 0; i < A.size(); ++i) {
    for (std::size_t j = 0; j < A.size(); ++j) {
      a(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
          A[i][j].as<double>();
    }
  }
  const Eigen::VectorXcd z = a.eigenvalues();
  std::vector<std::complex<double>> out;
  for (Eigen::Index i = 0; i < z.size(); ++i) out.push_back(std::log(z(i)) / kTs);
  return out;
}

TEST(IdentifyPlantCliTest, QuadrupleTankPolesWithinFivePercentOfTheLinearization) {
  const fs::path dir = fs::path(testing::TempDir()) / "ampc_identify_tank";
  fs::create_directories(dir);
  WriteTankLog(dir / "tank.csv", 6000, true);
  const std::string model = (dir / "tank.yaml").string();
  std::string out;
  ASSERT_EQ(RunAmpc("identify --plant quadruple_tank --log " +
                        (dir / "tank.csv").string() + " --order 2 --out " + model,
                    &out),
            0)
      << out;
  EXPECT_NE(out.find("one-point model"), std::string::npos) << out;
  const YAML::Node doc = YAML::LoadFile(model);
  EXPECT_EQ(doc["parameter"].as<std::string>(), "gamma1");
  ASSERT_EQ(doc["points"].size(), 1u);
  EXPECT_NEAR(doc["points"][0]["fit"]["operating_point.v2"].as<double>(), 3.0, 0.02);
  const std::vector<std::complex<double>> found = IdentifiedPoles(doc);
  ASSERT_EQ(found.size(), 4u);

  const auto plant = ampc::GetPlant("quadruple_tank", "minimum_phase", "plant");
  const Eigen::VectorXd p = plant->DefaultParameters();
  const auto [x0, u0] = plant->Equilibrium(p);
  const Eigen::VectorXcd truth = plant->Linearize(x0, u0, p).A.eigenvalues();
  // Each true pole to the nearest identified one, each identified pole used once.
  std::vector<bool> used(found.size(), false);
  for (Eigen::Index i = 0; i < truth.size(); ++i) {
    std::size_t best = 0;
    double dist = 1e300;
    for (std::size_t j = 0; j < found.size(); ++j) {
      if (!used[j] && std::abs(found[j] - truth(i)) < dist) {
        dist = std::abs(found[j] - truth(i));
        best = j;
      }
    }
    used[best] = true;
    std::printf("true %.5f 1/s (T = %.1f s), identified %.5f%+.5fi 1/s (%.2f %%)\n",
                truth(i).real(), -1.0 / truth(i).real(), found[best].real(),
                found[best].imag(), 100 * dist / std::abs(truth(i)));
    EXPECT_LE(dist, 0.05 * std::abs(truth(i))) << out;
  }
}

// The grey box on the same kind of log: the outlets and valve splits of the row.
TEST(IdentifyPlantCliTest, QuadrupleTankGreyBoxGivesTheRowsOutletsAndValves) {
  const fs::path dir = fs::path(testing::TempDir()) / "ampc_identify_tank_grey";
  fs::create_directories(dir);
  WriteTankLog(dir / "tank.csv", 3000, true);
  const std::string model = (dir / "grey.yaml").string();
  std::string out;
  ASSERT_EQ(RunAmpc("identify --plant quadruple_tank --model greybox --log " +
                        (dir / "tank.csv").string() + " --out " + model,
                    &out),
            0)
      << out;
  EXPECT_NE(out.find("gamma1"), std::string::npos) << out;
  const YAML::Node fit = YAML::LoadFile(model)["points"][0]["fit"];
  EXPECT_NEAR(fit["a1"].as<double>(), 0.071, 0.01 * 0.071) << out;
  EXPECT_NEAR(fit["a4"].as<double>(), 0.057, 0.01 * 0.057) << out;
  EXPECT_NEAR(fit["gamma1"].as<double>(), 0.70, 0.01 * 0.70) << out;
  EXPECT_NEAR(fit["gamma2"].as<double>(), 0.60, 0.01 * 0.60) << out;
}

TEST(IdentifyPlantCliTest, ColumnsByNameAndErrorsNamingFileAndColumn) {
  const fs::path dir = fs::path(testing::TempDir()) / "ampc_identify_tank_columns";
  fs::create_directories(dir);
  const std::string log = (dir / "nogamma.csv").string();
  WriteTankLog(log, 800, false);
  const std::string never = (dir / "never.yaml").string();
  fs::remove(never);
  std::string out;
  // The row's first stepping parameter is the default scheduling column: missing here.
  EXPECT_EQ(
      RunAmpc("identify --plant quadruple_tank --log " + log + " --out " + never, &out),
      2);
  EXPECT_NE(out.find("nogamma.csv: gamma1: column missing"), std::string::npos) << out;
  EXPECT_EQ(RunAmpc("identify --plant quadruple_tank --outputs h1,h3 --schedule none "
                    "--log " +
                        log + " --out " + never,
                    &out),
            2);
  EXPECT_NE(out.find("nogamma.csv: h3: column missing"), std::string::npos) << out;
  EXPECT_EQ(RunAmpc("identify --plant cart_pole --model greybox --log " + log +
                        " --out " + never,
                    &out),
            2);
  EXPECT_NE(out.find("no grey-box structure"), std::string::npos) << out;
  EXPECT_EQ(
      RunAmpc("identify --plant no_such_plant --log " + log + " --out " + never, &out),
      2);
  EXPECT_NE(out.find("no_such_plant"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(never));
  // Without a scheduling column: one grid point. Named columns without --plant (no
  // detrending asked: the same columns, the means removed with --detrend mean).
  const std::string one = (dir / "one.yaml").string();
  ASSERT_EQ(RunAmpc("identify --plant quadruple_tank --schedule none --log " + log +
                        " --out " + one,
                    &out),
            0)
      << out;
  EXPECT_EQ(YAML::LoadFile(one)["points"].size(), 1u);
  EXPECT_EQ(YAML::LoadFile(one)["inputs"][1].as<std::string>(), "v2");
  ASSERT_EQ(RunAmpc("identify --inputs v1,v2 --outputs h2 --schedule none --detrend mean "
                    "--log " +
                        log + " --out " + one,
                    &out),
            0)
      << out;
  const YAML::Node doc = YAML::LoadFile(one);
  EXPECT_EQ(doc["outputs"].size(), 1u);
  EXPECT_TRUE(doc["points"][0]["fit"]["operating_point.h2"].IsDefined());
}

}  // namespace
