#include "ampc/studies/engine/system_study.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "ampc/common/input_error.h"
#include "ampc/studies/controllers/registry.h"
#include "support/read_text.h"
#include "support/run_ampc.h"
#include "support/system_test_plants.h"

namespace ampc {
namespace {

namespace fs = std::filesystem;

// The test plant and a proportional controller row ("engine_test_p": u = u_eq +
// gain·(r − y) on the one output/input pair), registered once.
void RegisterTestRows() {
  static const bool done = [] {
    PlantDefinition plant;
    plant.name = "engine_first_order";
    plant.description = "test: dx/dt = -c x + b u + a";
    plant.build = [](const std::string& fidelity) {
      if (!fidelity.empty()) throw std::invalid_argument("no fidelities");
      return testing::MakeEngineFirstOrderPlant();
    };
    RegisterPlant(std::move(plant));
    ControllerDefinition c;
    c.name = "engine_test_p";
    c.label = "P (test)";
    c.description = "test: proportional on one output";
    SettingSpec gain;
    gain.key = "gain";
    gain.doc = "proportional gain";
    gain.number = 5.0;
    gain.Positive().Search(0.1, 100.0, true);
    c.settings = {gain};
    c.build_system = [](const ControllerSettings& s, const SystemContext& context) {
      if (s.Number("gain") > 1e6) throw std::invalid_argument("gain too large");
      return std::make_unique<testing::ProportionalTestController>(context.u_eq,
                                                                   s.Number("gain"));
    };
    RegisterController(std::move(c));
    return true;
  }();
  (void)done;
}

const char* kStudy = R"(plant: {model: engine_first_order, c: 0.5, u_max: 20}
controllers: [engine_test_p]
engine_test_p: {gain: 4}
scenario:
  duration: 2
  ts: 0.01
  references: {x: [[0, 0], [0.5, 1]]}
  events: [[1.25, a, 0.5]]
  noise: {x: 0.01}
  initial: {x: 0.1}
seeds: [3, 4, 5, 6]
)";

std::string ErrorOf(const std::string& text) {
  try {
    ParseSystemStudyConfig(text, "s.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SystemStudyConfig, ParsesEveryField) {
  RegisterTestRows();
  const SystemStudyConfig c = ParseSystemStudyConfig(kStudy, "s.yaml");
  EXPECT_EQ(c.plant_name, "engine_first_order");
  EXPECT_EQ(c.parameters, testing::EngineFirstOrderParameters(0.5, 1.0, 0.0, 20.0));
  ASSERT_EQ(c.controllers.size(), 1u);
  EXPECT_EQ(c.controllers[0].Number("gain"), 4.0);
  EXPECT_EQ(c.scenario.duration, 2.0);
  ASSERT_EQ(c.scenario.references.size(), 1u);
  EXPECT_EQ(c.scenario.references[0].second.points.size(), 2u);
  ASSERT_EQ(c.scenario.events.size(), 1u);
  EXPECT_EQ(c.scenario.events[0].parameter, "a");
  EXPECT_EQ(c.seeds, (std::vector<std::uint64_t>{3, 4, 5, 6}));
  // config.yaml's text reads back to the same configuration.
  const SystemStudyConfig back =
      ParseSystemStudyConfig(SystemStudyConfigYaml(c), "config.yaml");
  EXPECT_EQ(back.parameters, c.parameters);
  EXPECT_EQ(back.scenario, c.scenario);
  EXPECT_EQ(back.seeds, c.seeds);
  EXPECT_TRUE(back.controllers[0] == c.controllers[0]);
  // Ramps: {points, linear}.
  const SystemStudyConfig ramp = ParseSystemStudyConfig(
      "plant: {model: engine_first_order}\ncontrollers: [engine_test_p]\n"
      "scenario: {duration: 1, references: {x: {points: [[0, 0], [1, 1]], linear: "
      "true}}}",
      "r.yaml");
  EXPECT_TRUE(ramp.scenario.references[0].second.linear);
  EXPECT_EQ(ramp.seeds, std::vector<std::uint64_t>{1});
}

TEST(SystemStudyConfig, ErrorsNameTheField) {
  RegisterTestRows();
  const std::string head =
      "plant: {model: engine_first_order}\ncontrollers: [engine_test_p]\n";
  EXPECT_EQ(ErrorOf(head + "scenario: {references: {h3: [[0, 1]]}}"),
            "s.yaml: scenario.references.h3: unknown output (outputs: x)");
  EXPECT_EQ(ErrorOf(head + "scenario: {events: [[1, b, 2]]}"),
            "s.yaml: scenario.events[0]: parameter 'b' may not step during a run "
            "(stepping: a)");
  EXPECT_EQ(ErrorOf(head + "scenario: {events: [[1, a]]}"),
            "s.yaml: scenario.events[0]: expected [t, PARAMETER, value]");
  EXPECT_EQ(ErrorOf(head + "scenario: {initial: {v: 1}}"),
            "s.yaml: scenario.initial.v: unknown state (states: x)");
  EXPECT_EQ(ErrorOf(head + "scenario: {noise: {x: -1}}"),
            "s.yaml: scenario.noise.x: must be a finite number >= 0");
  EXPECT_EQ(ErrorOf(head + "scenario: {disturbances: {w: [[0, 1]]}}"),
            "s.yaml: scenario.disturbances.w: unknown input (inputs: u)");
  EXPECT_NE(
      ErrorOf(head + "scenario: {speed: 3}").find("s.yaml: scenario.speed: unknown key"),
      std::string::npos)
      << ErrorOf(head + "scenario: {speed: 3}");
  EXPECT_NE(ErrorOf(head + "colour: red").find("s.yaml: colour: unknown key"),
            std::string::npos)
      << ErrorOf(head + "colour: red");
  EXPECT_NE(
      ErrorOf(head + "engine_test_p: {gain: -1}").find("s.yaml: engine_test_p.gain"),
      std::string::npos)
      << ErrorOf(head + "engine_test_p: {gain: -1}");
  EXPECT_NE(ErrorOf(head + "seeds: [1, 1]").find("s.yaml: seeds: seed 1 is repeated"),
            std::string::npos);
  EXPECT_NE(ErrorOf("plant: {model: nope}\ncontrollers: [engine_test_p]")
                .find("s.yaml: plant.model: unknown plant"),
            std::string::npos)
      << ErrorOf("plant: {model: nope}\ncontrollers: [engine_test_p]");
  EXPECT_NE(ErrorOf("plant: {model: engine_first_order, zz: 1}\ncontrollers: "
                    "[engine_test_p]")
                .find("s.yaml: plant.zz"),
            std::string::npos);
  EXPECT_NE(ErrorOf("plant: {model: engine_first_order, u_max: 0}\ncontrollers: "
                    "[engine_test_p]")
                .find("s.yaml: plant.u_max"),
            std::string::npos);
  EXPECT_NE(ErrorOf("plant: {model: engine_first_order}\ncontrollers: [nope]")
                .find("s.yaml: controllers[0]: unknown controller"),
            std::string::npos);
  EXPECT_EQ(ErrorOf("controllers: [engine_test_p]"),
            "s.yaml: plant: missing (plant: {model: NAME, PARAMETER: value})");
  EXPECT_EQ(ErrorOf("plant: {model: engine_first_order}"),
            "s.yaml: controllers: missing (a list of controller names)");
}

TEST(SystemStudyConfig, PlantOverrideKeepsWhatTheNewRowHas) {
  RegisterTestRows();
  // The file's c and u_max have no meaning on the cart-pole: dropped; the scenario's
  // names are then checked against the cart-pole's.
  const SystemStudyConfig c = ParseSystemStudyConfig(
      "plant: {model: engine_first_order, u_max: 3}\ncontrollers: [engine_test_p]\n"
      "scenario: {duration: 1, references: {x: [[0, 0.1]]}}",
      "s.yaml", "cart_pole");
  EXPECT_EQ(c.plant_name, "cart_pole");
  EXPECT_EQ(c.parameters, c.plant->DefaultParameters());
  try {
    ParseSystemStudyConfig(kStudy, "s.yaml", "cart_pole");
    ADD_FAILURE() << "expected an error: the events name a, which the cart-pole lacks";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "scenario.events[0]");
  }
}

TEST(RunSystemStudy, SameResultWhateverTheThreadCount) {
  RegisterTestRows();
  const SystemStudyConfig c = ParseSystemStudyConfig(kStudy, "s.yaml");
  const SystemStudyResult one = RunSystemStudy(c, 1);
  const SystemStudyResult three = RunSystemStudy(c, 3);
  ASSERT_EQ(one.results.size(), 1u);
  ASSERT_EQ(one.results[0].runs.size(), 4u);
  for (std::size_t s = 0; s < 4; ++s) {
    const auto& a = one.results[0].runs[s];
    const auto& b = three.results[0].runs[s];
    ASSERT_EQ(a.rows.size(), 200u);
    for (std::size_t k = 0; k < a.rows.size(); ++k) {
      ASSERT_EQ(a.rows[k].y_meas, b.rows[k].y_meas);
      ASSERT_EQ(a.rows[k].u, b.rows[k].u);
    }
    EXPECT_EQ(a.metrics.iae, b.metrics.iae);
  }
  // Seeds differ; the scheduling value follows the event.
  EXPECT_NE(one.results[0].runs[0].rows[5].y_meas, one.results[0].runs[1].rows[5].y_meas);
  EXPECT_EQ(one.results[0].runs[0].rows[124].scheduling(0), 0.0);
  EXPECT_EQ(one.results[0].runs[0].rows[126].scheduling(0), 0.5);

  const fs::path a = fs::path(::testing::TempDir()) / "engine_threads_1";
  const fs::path b = fs::path(::testing::TempDir()) / "engine_threads_3";
  fs::remove_all(a);
  fs::remove_all(b);
  WriteSystemStudy(one, a.string(), false);
  WriteSystemStudy(three, b.string(), false);
  for (const char* f :
       {"metrics.json", "config.yaml", "report.md", "traces/engine_test_p_seed5.csv"}) {
    EXPECT_EQ(testing::ReadText(a / f), testing::ReadText(b / f)) << f;
  }
  EXPECT_FALSE(fs::exists(a / "figures"));
}

TEST(RunSystemStudy, AControllerRefusingThePlantNamesTheFile) {
  RegisterTestRows();
  // The robot's cascades run on the robot's row only.
  const SystemStudyConfig c = ParseSystemStudyConfig(
      "plant: {model: engine_first_order}\ncontrollers: [pid_pid]", "s.yaml");
  try {
    RunSystemStudy(c, 1);
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "s.yaml");
    EXPECT_NE(e.problem().find("pid_pid"), std::string::npos) << e.what();
  }
}

TEST(RunSystemStudy, DesignFailureIsADesignError) {
  RegisterTestRows();
  SystemStudyConfig c = ParseSystemStudyConfig(kStudy, "s.yaml");
  c.controllers[0].SetNumber("gain", 1e7);
  EXPECT_THROW(RunSystemStudy(c, 1), DesignError);
}

TEST(AmpcStudyRun, CartPoleWithLqgEndToEnd) {
  const fs::path dir = fs::path(::testing::TempDir()) / "engine_study_run";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path config = dir / "cart_pole.yaml";
  std::ofstream(config) << R"(plant: {model: cart_pole}
controllers: [lqg]
scenario:
  duration: 6
  ts: 0.02
  references: {x: [[0, 0], [1, 0.3]]}
  events: [[3, payload, 0.05]]
  noise: {x: 0.001, theta: 0.001}
  initial: {theta: 0.05}
seeds: [1, 2]
)";
  const fs::path out = dir / "out";
  std::string output;
  ASSERT_EQ(testing::RunAmpcExe("study run --config " + config.string() + " --out " +
                                    out.string() + " --threads 2 --quiet",
                                &output),
            0)
      << output;
  EXPECT_NE(output.find("report: "), std::string::npos);
  for (const char* f :
       {"metrics.json", "config.yaml", "report.md", "traces/lqg_seed1.csv",
        "traces/lqg_seed2.csv", "figures/lqg.png", "figures/compare_outputs.png"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  const auto metrics = nlohmann::json::parse(testing::ReadText(out / "metrics.json"));
  EXPECT_EQ(metrics["plant"], "cart_pole");
  EXPECT_EQ(metrics["outputs"][1]["name"], "theta");
  EXPECT_EQ(metrics["inputs"][0]["unit"], "N");
  const auto& runs = metrics["controllers"]["lqg"]["runs"];
  ASSERT_EQ(runs.size(), 2u);
  for (const auto& run : runs) {
    // LQG stabilizes the pole through the step and the payload change.
    EXPECT_FALSE(run["failed"].get<bool>());
    EXPECT_EQ(run["samples"], 300);
    EXPECT_LT(run["mae"][1].get<double>(), 0.2);
  }
  const std::string trace = testing::ReadText(out / "traces/lqg_seed1.csv");
  EXPECT_EQ(trace.substr(0, trace.find('\n')),
            "t,x,theta,x_dot,theta_dot,y_x,y_theta,y_meas_x,y_meas_theta,r_x,r_theta,"
            "u_force,p_payload,qp_time_us,fallback");
  const std::string report = testing::ReadText(out / "report.md");
  EXPECT_NE(report.find("IAE theta (rad·s)"), std::string::npos);
  EXPECT_NE(report.find("| LQG |"), std::string::npos);
  // Every table of the report has as many cells in each line as in its header (a bar
  // inside a cell is escaped).
  {
    std::istringstream lines(report);
    std::size_t header_cells = 0;
    for (std::string line; std::getline(lines, line);) {
      if (line.empty() || line.front() != '|') {
        header_cells = 0;
        continue;
      }
      std::size_t bars = 0;
      for (std::size_t i = 0; i < line.size(); ++i) {
        if (line[i] == '|' && (i == 0 || line[i - 1] != '\\')) ++bars;
      }
      if (header_cells == 0) header_cells = bars;
      EXPECT_EQ(bars, header_cells) << line;
    }
  }

  // A second run replaces the folder; a bad file exits 2 with one line and leaves it.
  std::ofstream(config) << "plant: {model: cart_pole}\ncontrollers: [lqg]\n"
                           "scenario: {references: {h3: [[0, 1]]}}\n";
  ASSERT_EQ(testing::RunAmpcExe("study run --config " + config.string() + " --out " +
                                    out.string() + " --no-figures",
                                &output),
            2)
      << output;
  EXPECT_EQ(output, "ampc: " + config.string() +
                        ": scenario.references.h3: unknown output (outputs: x, theta)\n");
  EXPECT_TRUE(fs::exists(out / "figures/lqg.png"));
  ASSERT_EQ(testing::RunAmpcExe("study run --config " + config.string() + " --out " +
                                    out.string() + " --plant nope",
                                &output),
            2)
      << output;
  EXPECT_NE(output.find("--plant: unknown plant"), std::string::npos) << output;
}

}  // namespace
}  // namespace ampc
