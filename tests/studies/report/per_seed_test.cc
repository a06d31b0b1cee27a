// The outputs over seeds can be checked by hand: per_seed.csv holds every scalar metric
// of every run (the keys of metrics.json), from which statistics.json's means follow;
// a sample of one run shows no interval.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "ampc/common/csv.h"
#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/engine/study_engine.h"
#include "ampc/studies/report/report.h"
#include "support/read_text.h"
#include "support/run_ampc.h"

namespace ampc {
namespace {
namespace per_seed {  // its own names in the unity build of the test program

namespace fs = std::filesystem;
using Json = nlohmann::json;

using ampc::testing::ReadText;

StudyConfig ShortStudy() {
  StudyConfig config;
  config.scenario.duration = 1.0;
  config.scenario.plant = "rigid";
  config.scenario.reference.points = {{0, 0}};
  config.scenario.payload.points = {{0, 0}};
  config.controllers = {"pid_pid", "lqg_lqg"};
  return config;
}

TEST(PerSeedTest, OneRunShowsTheMeanWithoutAnInterval) {
  const std::vector<ControllerSamples> one = RunStudyOverSeeds(ShortStudy(), {7});
  const std::string md = StatisticsMarkdown(one);
  EXPECT_EQ(md.find("±", md.find("| IAE x")), std::string::npos) << md;
  EXPECT_NE(md.find("n = 1: no interval"), std::string::npos) << md;
  const std::vector<ControllerSamples> two = RunStudyOverSeeds(ShortStudy(), {7, 8});
  const std::string md2 = StatisticsMarkdown(two);
  EXPECT_NE(md2.find("±", md2.find("| IAE x")), std::string::npos) << md2;
  EXPECT_EQ(md2.find("no interval"), std::string::npos) << md2;
}

TEST(PerSeedTest, PerSeedCsvReproducesTheMeansOfStatisticsJson) {
  const fs::path dir = fs::path(::testing::TempDir()) / "per_seed_study";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path config = dir / "short.yaml";
  std::ofstream(config) << "scenario: {duration: 1, plant: rigid, reference: [[0, 0]], "
                           "payload: [[0, 0]]}\ncontrollers: [pid_pid, lqg_lqg]\n";
  const fs::path out = dir / "study";
  std::string output;
  ASSERT_EQ(ampc::testing::RunAmpcExe("study paper --quiet --no-figures --config " +
                                          config.string() + " --seeds 3..4 --out " +
                                          out.string(),
                                      &output),
            0)
      << output;

  std::ifstream in(out / "per_seed.csv");
  ASSERT_TRUE(in) << "no per_seed.csv";
  CsvReader reader(in, "per_seed.csv");
  std::vector<std::string> header;
  ASSERT_TRUE(reader.Next(&header));
  ASSERT_GE(header.size(), 4u);
  EXPECT_EQ(header[0], "controller");
  EXPECT_EQ(header[1], "seed");
  EXPECT_EQ(header.back(), "error");
  // Every scalar of metrics.json is a column, by the same key.
  const Json metrics = Json::parse(ReadText(out / "metrics.json"));
  for (const auto& [key, value] : metrics["controllers"]["pid_pid"].items()) {
    if (!value.is_primitive() || value.is_string()) continue;
    EXPECT_NE(std::find(header.begin(), header.end(), key), header.end()) << key;
  }
  const auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) -
                                    header.begin());
  };
  const std::size_t iae = column("iae_x");
  ASSERT_LT(iae, header.size());

  std::map<std::string, std::vector<double>> iae_x;
  std::map<std::string, std::vector<std::string>> seeds;
  std::vector<std::string> row;
  while (reader.Next(&row)) {
    ASSERT_EQ(row.size(), header.size()) << reader.where();
    EXPECT_EQ(row.back(), "") << "every run completed";
    iae_x[row[0]].push_back(reader.Number(row[iae], "iae_x"));
    seeds[row[0]].push_back(row[1]);
  }
  ASSERT_EQ(iae_x.size(), 2u);
  const Json stats = Json::parse(ReadText(out / "statistics.json"));
  for (const char* name : {"pid_pid", "lqg_lqg"}) {
    EXPECT_EQ(seeds[name], (std::vector<std::string>{"3", "4"})) << name;
    const std::vector<double>& v = iae_x[name];
    ASSERT_EQ(v.size(), 2u) << name;
    const double mean = (v[0] + v[1]) / 2.0;
    const double expected = stats["controllers"][name]["iae_x"]["mean"].get<double>();
    EXPECT_GT(expected, 0.0) << name;
    EXPECT_LE(std::abs(mean - expected), 1e-12 * std::abs(expected)) << name;
  }
  fs::remove_all(dir);
}

}  // namespace per_seed
}  // namespace
}  // namespace ampc
