// `ampc study paper --seeds` with a plant spread (section `uncertainty`): seed s draws
// the plant deterministically from s with the sweep's draw code, every controller of a
// seed runs that same plant (paired), and no spread leaves today's runs as they were.

#include "ampc/studies/engine/plant_uncertainty.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "ampc/common/input_error.h"
#include "ampc/common/number_text.h"
#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/engine/study_engine.h"
#include "ampc/studies/engine/study_output.h"
#include "ampc/studies/report/report.h"
#include "ampc/studies/sweeps/sweep.h"
#include "support/read_text.h"

namespace ampc {
namespace {
namespace plant_uncertainty {  // its own names in the unity build of the test program

namespace fs = std::filesystem;

const PlantSpread kSpread = {{"link_masses", 0.1}, {"link_lengths", 0.1}};

StudyConfig ShortStudy() {
  StudyConfig config;
  config.scenario.duration = 2.0;
  config.scenario.plant = "rigid";
  config.scenario.reference.points = {{0, 0}, {0.5, 0.2}};
  config.scenario.payload.points = {{0, 0}, {1.0, 0.2}};
  config.controllers = {"pid_pid", "lqg_lqg"};
  return config;
}

using ampc::testing::ReadText;

TEST(PlantUncertaintyTest, TheSameSeedDrawsTheSamePlantAndAnotherSeedAnother) {
  const PlantParameters nominal;
  const PlantParameters a = DrawPlant(nominal, kSpread, 5, 0);
  EXPECT_TRUE(a == DrawPlant(nominal, kSpread, 5, 0));
  EXPECT_FALSE(a == DrawPlant(nominal, kSpread, 6, 0));
  EXPECT_FALSE(a == nominal);
  // Only the spread parameters move, each within its spread.
  EXPECT_EQ(a.base_mass, nominal.base_mass);
  EXPECT_EQ(a.servo_kp, nominal.servo_kp);
  for (std::size_t i = 0; i < nominal.link_masses.size(); ++i) {
    EXPECT_LE(std::abs(a.link_masses[i] / nominal.link_masses[i] - 1.0), 0.1);
    EXPECT_LE(std::abs(a.link_lengths[i] / nominal.link_lengths[i] - 1.0), 0.1);
    EXPECT_NE(a.link_masses[i], nominal.link_masses[i]);  // each element drawn
  }
  // No spread, or a spread of 0: the nominal plant exactly.
  EXPECT_TRUE(DrawPlant(nominal, {}, 5, 0) == nominal);
  EXPECT_TRUE(DrawPlant(nominal, {{"link_masses", 0.0}}, 5, 0) == nominal);
}

TEST(PlantUncertaintyTest, SeedSDrawsTheSweepsDrawZeroOfMonteCarloSeedS) {
  // One draw code for both: the study's seed s is the sweep's draw 0 with seed s.
  StudyConfig config = ShortStudy();
  config.uncertainty.plant = kSpread;
  SweepSpec sweep;
  sweep.base = ShortStudy();
  sweep.monte_carlo.draws = 3;
  sweep.monte_carlo.plant = kSpread;
  for (const std::uint64_t s : {1u, 9u}) {
    sweep.monte_carlo.seed = s;
    EXPECT_TRUE(MakeSweepJob(sweep, 0).simulated == SeedPlant(config, s)) << s;
  }
  config.uncertainty.plant.clear();
  EXPECT_TRUE(SeedPlant(config, 9) == config.plant);
}

TEST(PlantUncertaintyTest, EveryControllerOfASeedRunsTheSameDrawnPlant) {
  StudyConfig config = ShortStudy();
  config.uncertainty.plant = kSpread;
  const std::vector<std::uint64_t> seeds = {3, 4};
  const std::vector<ControllerSamples> over = RunStudyOverSeeds(config, seeds, 2);
  ASSERT_EQ(over.size(), 2u);
  // The same bytes whatever the thread count.
  EXPECT_EQ(PerSeedCsv(seeds, over),
            PerSeedCsv(seeds, RunStudyOverSeeds(config, seeds, 1)));
  for (const ControllerSamples& c : over) {
    for (std::size_t k = 0; k < seeds.size(); ++k) {
      SCOPED_TRACE(c.name + " seed " + std::to_string(seeds[k]));
      ASSERT_TRUE(c.runs[k].error.empty()) << c.runs[k].error;
      Scenario scenario = config.scenario;
      scenario.noise.seed = seeds[k];
      // Designed on the nominal plant, run on the seed's draw.
      const RunMetrics drawn = RunController(config.Settings(c.name), scenario,
                                             config.plant, SeedPlant(config, seeds[k]))
                                   .metrics;
      EXPECT_EQ(c.runs[k].iae_x, drawn.iae_x);
      EXPECT_EQ(c.runs[k].isci, drawn.isci);
      const RunMetrics nominal =
          RunController(config.Settings(c.name), scenario, config.plant).metrics;
      EXPECT_NE(c.runs[k].iae_x, nominal.iae_x);  // the draw reaches the plant
    }
  }
}

TEST(PlantUncertaintyTest, NoSpreadRunsTheNominalPlantAsBefore) {
  StudyConfig config = ShortStudy();
  const std::vector<ControllerSamples> plain = RunStudyOverSeeds(config, {3});
  config.uncertainty.plant = {{"link_masses", 0.0}, {"servo_kp", 0.0}};
  const std::vector<ControllerSamples> zero = RunStudyOverSeeds(config, {3});
  for (std::size_t c = 0; c < plain.size(); ++c) {
    Scenario scenario = config.scenario;
    scenario.noise.seed = 3;
    const RunMetrics nominal =
        RunController(config.Settings(plain[c].name), scenario, config.plant).metrics;
    EXPECT_EQ(plain[c].runs[0].iae_x, nominal.iae_x);
    EXPECT_EQ(zero[c].runs[0].iae_x, nominal.iae_x);
    EXPECT_EQ(zero[c].runs[0].ise_theta, nominal.ise_theta);
  }
}

TEST(PlantUncertaintyTest, ADrawnPlantTooStiffForRk4IsAFailedRun) {
  const StudyConfig config = ShortStudy();
  PlantIntegration rk4;
  EXPECT_NO_THROW(CheckRk4Stable(config.plant, config.scenario, rk4));
  Scenario full = config.scenario;
  full.plant = "full";
  EXPECT_NO_THROW(CheckRk4Stable(config.plant, full, rk4));  // |λ|·dt = 2.58
  rk4.dt = 1.2e-3;  // the servo mode's ≈ −2580 1/s leaves RK4's region (−2.785)
  EXPECT_THROW(CheckRk4Stable(config.plant, full, rk4), std::invalid_argument);
  PlantIntegration rk45;
  rk45.integrator = IntegratorKind::kRk45;
  rk45.dt = 1.2e-3;
  EXPECT_NO_THROW(CheckRk4Stable(config.plant, full, rk45));
  // In a study over seeds the run is kept as a failed run, with the remedy named.
  StudyConfig stiff = ShortStudy();
  stiff.scenario = full;
  stiff.integration.dt = 1.2e-3;
  stiff.uncertainty.plant = {{"link_masses", 0.01}};
  const std::vector<ControllerSamples> over = RunStudyOverSeeds(stiff, {1});
  EXPECT_NE(over[0].runs[0].error.find("rk45"), std::string::npos)
      << over[0].runs[0].error;
}

TEST(PlantUncertaintyTest, TheSectionIsReadCheckedAndWrittenBack) {
  const StudyConfig c = ParseStudyConfig(
      "uncertainty:\n  plant: {link_lengths: 0.05, link_masses: 0.1}\n", "u.yaml");
  // In the fixed order of the parameters, whatever the file's.
  ASSERT_EQ(c.uncertainty.plant.size(), 2u);
  EXPECT_EQ(c.uncertainty.plant[0], (std::pair<std::string, double>{"link_masses", 0.1}));
  EXPECT_EQ(c.uncertainty.plant[1],
            (std::pair<std::string, double>{"link_lengths", 0.05}));
  EXPECT_TRUE(ParseStudyConfig(StudyConfigYaml(c), "again") == c);
  EXPECT_FALSE(c == StudyConfig{});
  const auto field_of = [](const std::string& text) {
    try {
      ParseStudyConfig(text, "u.yaml");
    } catch (const InputError& e) {
      return e.field();
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(field_of("uncertainty: {noise: 1}\n"), "uncertainty.noise");
  EXPECT_EQ(field_of("uncertainty: {plant: {link_mass: 0.1}}\n"),
            "uncertainty.plant.link_mass");
  EXPECT_EQ(field_of("uncertainty: {plant: {link_masses: 1.5}}\n"),
            "uncertainty.plant.link_masses");
  EXPECT_EQ(field_of("uncertainty: [1]\n"), "uncertainty");
  EXPECT_EQ(PlantSpreadText(c.uncertainty.plant), "link masses ±10 %, link lengths ±5 %");
}

TEST(PlantUncertaintyTest, TheStudyFolderSaysWhatTheIntervalsCover) {
  StudyConfig config = ShortStudy();
  config.uncertainty.plant = kSpread;
  const std::vector<std::uint64_t> seeds = {3, 4};
  StudyOutputOptions options;
  options.out_dir = fs::path(::testing::TempDir()) / "plant_uncertainty_study";
  fs::remove_all(options.out_dir);
  options.figures = false;
  options.seeds = seeds;
  options.seed_runs = RunStudyOverSeeds(config, seeds);
  WriteStudyOutputs(config, RunStudy(config), options);
  const std::string md = ReadText(options.out_dir / "report.md");
  EXPECT_NE(md.find("## Over 2 seeds: sensor noise and plant draws"), std::string::npos);
  EXPECT_NE(
      md.find("sensor noise and plant draws: link masses ±10 %, link lengths ±10 %"),
      std::string::npos)
      << md;
  const auto stats = nlohmann::json::parse(ReadText(options.out_dir / "statistics.json"));
  EXPECT_EQ(stats["uncertainty"]["plant_spread"]["link_masses"], 0.1);
  EXPECT_EQ(stats["uncertainty"]["covers"],
            "sensor noise and plant draws: link masses ±10 %, link lengths ±10 %");
  // plant_draws.csv: the seed, then every drawn value, as SeedPlant draws it.
  std::istringstream draws(ReadText(options.out_dir / "plant_draws.csv"));
  std::string header, row;
  std::getline(draws, header);
  std::getline(draws, row);
  EXPECT_EQ(header.rfind("seed,link_masses.0,link_masses.1", 0), 0u) << header;
  const PlantParameters p3 = SeedPlant(config, 3);
  EXPECT_EQ(row.rfind("3," + NumberText(p3.link_masses[0]) + ",", 0), 0u) << row;

  // Without a spread: sensor noise only, no plant_draws.csv.
  config.uncertainty.plant.clear();
  options.seed_runs = RunStudyOverSeeds(config, seeds);
  WriteStudyOutputs(config, RunStudy(config), options);
  EXPECT_NE(ReadText(options.out_dir / "report.md").find("sensor noise only"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(options.out_dir / "plant_draws.csv"));
  EXPECT_EQ(nlohmann::json::parse(
                ReadText(options.out_dir / "statistics.json"))["uncertainty"]["covers"],
            "sensor noise only");
}

}  // namespace plant_uncertainty
}  // namespace
}  // namespace ampc
