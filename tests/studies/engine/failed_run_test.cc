// A study run that throws is an error, never a fall: RunStudyOverSeeds keeps its message
// (RunMetrics::error), the statistics leave it out and count it, the report lists it and
// `ampc study paper` writes everything and then exits 1.

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "ampc/studies/cli/cli.h"
#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/engine/study_engine.h"
#include "ampc/studies/report/report.h"
#include "support/read_text.h"

namespace ampc {
namespace {
namespace failed_run {  // its own names in the unity build of the test program

namespace fs = std::filesystem;

constexpr char kMessage[] = "test_throws: step failed on purpose";

// Balances like a stiff PD; on its fourth step it throws when the first position it
// measured was below 0 (the sign of the first noise sample: some seeds throw, some not).
class ThrowsOnNoiseCascade final : public CascadeController {
 public:
  std::string_view name() const override { return "test_throws"; }
  CascadeOutput Step(const CascadeMeasurement& m) override {
    if (steps_ == 0) first_x_ = m.x;
    if (++steps_ == 4 && first_x_ < 0.0) throw std::runtime_error(kMessage);
    CascadeOutput out;
    out.torque = 200.0 * m.theta;
    return out;
  }
  void Reset() override { steps_ = 0; }

 private:
  int steps_ = 0;
  double first_x_ = 0.0;
};

void EnsureThrowingController() {
  static const bool done = [] {
    ControllerDefinition d;
    d.name = "test_throws";
    d.label = "Throws";
    d.build = [](const ControllerSettings&, const ControllerContext&) {
      return std::unique_ptr<CascadeController>(std::make_unique<ThrowsOnNoiseCascade>());
    };
    RegisterController(std::move(d));
    return true;
  }();
  (void)done;
}

StudyConfig ShortStudy() {
  StudyConfig config;
  config.scenario.duration = 0.5;
  config.scenario.plant = "rigid";
  config.scenario.reference.points = {{0, 0}};
  config.scenario.payload.points = {{0, 0}};
  config.controllers = {"test_throws", "pid_pid"};
  return config;
}

const std::vector<std::uint64_t> kSeeds = {1, 2, 3, 4, 5, 6, 7, 8};

using Json = nlohmann::json;

TEST(FailedRunTest, ARunThatThrowsIsAnErrorNotAFall) {
  EnsureThrowingController();
  const std::vector<ControllerSamples> samples =
      RunStudyOverSeeds(ShortStudy(), kSeeds, 2);
  ASSERT_EQ(samples.size(), 2u);
  std::size_t failed = 0;
  for (std::size_t k = 0; k < kSeeds.size(); ++k) {
    const RunMetrics& m = samples[0].runs[k];
    EXPECT_FALSE(m.fell) << "seed " << kSeeds[k];
    EXPECT_FALSE(m.fell_at.has_value()) << "seed " << kSeeds[k];
    if (!m.error.empty()) {
      ++failed;
      EXPECT_EQ(m.error,
                "noise seed " + std::to_string(kSeeds[k]) + ": " + std::string(kMessage));
      EXPECT_EQ(m.samples, 0u);
    } else {
      EXPECT_GT(m.samples, 0u) << "seed " << kSeeds[k];
    }
    EXPECT_TRUE(samples[1].runs[k].error.empty());
  }
  // Both kinds occur on these seeds, so the statistics below mix them.
  ASSERT_GT(failed, 0u);
  ASSERT_LT(failed, kSeeds.size());
  const std::size_t completed = kSeeds.size() - failed;

  const Json stats = Json::parse(StatisticsJson(kSeeds, samples));
  const Json& t = stats["controllers"]["test_throws"];
  EXPECT_EQ(t["falls"], 0);
  ASSERT_EQ(t["errors"].size(), failed);
  EXPECT_NE(t["errors"][0].get<std::string>().find(kMessage), std::string::npos);
  EXPECT_EQ(t["iae_x"]["n"], completed) << "the failed runs are no data points";
  EXPECT_EQ(stats["controllers"]["pid_pid"]["iae_x"]["n"], kSeeds.size());
  EXPECT_EQ(stats["controllers"]["pid_pid"]["errors"].size(), 0u);
  EXPECT_EQ(stats["paired_differences"]["test_throws - pid_pid"]["iae_x"]["n"],
            completed);

  const std::vector<std::string> listed = FailedRuns(samples);
  ASSERT_EQ(listed.size(), failed);
  EXPECT_EQ(listed[0].rfind("Throws, noise seed ", 0), 0u) << listed[0];
  const std::string md = StatisticsMarkdown(samples);
  EXPECT_NE(md.find(std::to_string(failed) + " run(s) failed"), std::string::npos) << md;
  EXPECT_NE(md.find(listed[0]), std::string::npos) << md;
}

int RunAmpcInProcess(std::vector<std::string> args) {
  args.insert(args.begin(), "ampc");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  return RunAmpc(static_cast<int>(argv.size()), argv.data());
}

using ampc::testing::ReadText;

// The command: every output written, the report listing the failed runs, exit 1.
TEST(FailedRunTest, AStudyWithAFailedRunWritesItsOutputsAndExitsOne) {
  EnsureThrowingController();
  // The single run on the scenario's own seed must complete: take a seed that does.
  const std::vector<ControllerSamples> probe = RunStudyOverSeeds(ShortStudy(), kSeeds);
  std::uint64_t good_seed = 0;
  for (std::size_t k = 0; k < kSeeds.size(); ++k) {
    if (probe[0].runs[k].error.empty()) good_seed = kSeeds[k];
  }
  ASSERT_NE(good_seed, 0u);
  const fs::path dir = fs::path(::testing::TempDir()) / "failed_run_study";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path config = dir / "short.yaml";
  {
    std::ofstream out(config);
    out << "scenario: {duration: 0.5, plant: rigid, reference: [[0, 0]], payload: [[0, "
           "0]], noise: {seed: "
        << good_seed << "}}\ncontrollers: [test_throws, pid_pid]\n";
  }
  const fs::path out = dir / "study";
  EXPECT_EQ(RunAmpcInProcess({"study", "paper", "--quiet", "--no-figures", "--config",
                              config.string(), "--seeds", "1..8", "--out", out.string()}),
            1);
  ASSERT_TRUE(fs::exists(out / "metrics.json"));
  const Json metrics = Json::parse(ReadText(out / "metrics.json"));
  EXPECT_EQ(metrics["controllers"]["test_throws"]["fell"], false);
  const Json stats = Json::parse(ReadText(out / "statistics.json"));
  EXPECT_GT(stats["controllers"]["test_throws"]["errors"].size(), 0u);
  const std::string report = ReadText(out / "report.md");
  EXPECT_NE(report.find("run(s) failed"), std::string::npos) << report;
  EXPECT_NE(report.find(kMessage), std::string::npos) << report;
  // per_seed.csv: a failed run has its message and no metric values.
  const std::string csv = ReadText(out / "per_seed.csv");
  const std::size_t row = csv.find("\ntest_throws,");
  ASSERT_NE(row, std::string::npos) << csv;
  std::size_t failed_rows = 0;
  std::istringstream lines(csv);
  for (std::string line; std::getline(lines, line);) {
    if (line.find(kMessage) == std::string::npos) continue;
    ++failed_rows;
    EXPECT_EQ(line.rfind("test_throws,", 0), 0u) << line;
    EXPECT_NE(line.find(",,,"), std::string::npos) << "metrics left empty: " << line;
  }
  EXPECT_EQ(failed_rows, stats["controllers"]["test_throws"]["errors"].size());
}

}  // namespace failed_run
}  // namespace
}  // namespace ampc
