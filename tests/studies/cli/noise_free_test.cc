// `ampc study paper` runs every controller once more with the sensor noise off: the
// effort without noise is written beside (metrics_noise_free.json), shown beside the
// effort claim (its verdict on the configured runs) and in the report.

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/read_text.h"
#include "support/run_ampc.h"

namespace ampc {
namespace {
namespace noise_free {  // its own names in the unity build of the test program

namespace fs = std::filesystem;
using Json = nlohmann::json;

using ampc::testing::ReadText;

TEST(NoiseFreeEffortTest, StudyPaperReportsTheEffortWithoutSensorNoise) {
  const fs::path dir = fs::path(::testing::TempDir()) / "noise_free_study";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path config = dir / "short.yaml";
  std::ofstream(config)
      << "scenario: {duration: 3, plant: rigid, reference: [[0, 0], [0.5, "
         "0.2]], payload: [[0, 0], [1.5, 0.2]]}\n"
         "controllers: [pid_pid, lqg_lqg, fbl_lqg, ampc_lqg]\n";
  const fs::path out = dir / "study";
  std::string output;
  ASSERT_EQ(ampc::testing::RunAmpcExe("study paper --quiet --no-figures --config " +
                                          config.string() + " --out " + out.string(),
                                      &output),
            0)
      << output;
  const Json noisy = Json::parse(ReadText(out / "metrics.json"));
  const Json quiet = Json::parse(ReadText(out / "metrics_noise_free.json"));
  // metrics.json is the configured run; the other the same scenario without noise.
  EXPECT_GT(noisy["scenario"]["noise"]["sigma_x"].get<double>(), 0.0);
  EXPECT_EQ(quiet["scenario"]["noise"]["sigma_x"].get<double>(), 0.0);
  EXPECT_EQ(quiet["scenario"]["noise"]["sigma_theta"].get<double>(), 0.0);
  EXPECT_EQ(quiet["scenario"]["reference"], noisy["scenario"]["reference"]);
  const Json claims = Json::parse(ReadText(out / "claims.json"));
  const Json* effort = nullptr;
  for (const Json& c : claims["paper"]) {
    if (c["claim"].get<std::string>().rfind("PID/PID needs", 0) == 0) effort = &c;
  }
  ASSERT_NE(effort, nullptr);
  for (const char* name : {"pid_pid", "lqg_lqg", "fbl_lqg", "ampc_lqg"}) {
    const double with = noisy["controllers"][name]["isci"].get<double>();
    const double without = quiet["controllers"][name]["isci"].get<double>();
    EXPECT_NE(with, without) << name;  // the noise drives torque chatter
    EXPECT_EQ((*effort)["noise_free"][name].get<double>(), without) << name;
  }
  // The verdict is on the configured runs: its comparisons use metrics.json's ISCI.
  const Json& first = (*effort)["comparisons"][0];
  EXPECT_DOUBLE_EQ(
      first["difference"].get<double>(),
      noisy["controllers"][first["a"].get<std::string>()]["isci"].get<double>() -
          noisy["controllers"][first["b"].get<std::string>()]["isci"].get<double>());
  const std::string report = ReadText(out / "report.md");
  EXPECT_NE(report.find("## Control effort without sensor noise"), std::string::npos);
  EXPECT_NE(report.find("without sensor noise (σ = 0, one run each)"), std::string::npos);
  EXPECT_NE(report.find("share from the noise"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace noise_free
}  // namespace
}  // namespace ampc
