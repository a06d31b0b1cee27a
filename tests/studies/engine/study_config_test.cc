#include "ampc/studies/engine/study_config.h"

#include <gtest/gtest.h>

#include "ampc/common/input_error.h"
#include "ampc/studies/controllers/pid_cascade.h"

namespace ampc {
namespace {

TEST(StudyConfigTest, EmptyFileGivesThePaperScenario) {
  const StudyConfig c = ParseStudyConfig("", "empty.yaml");
  EXPECT_DOUBLE_EQ(c.scenario.duration, 200.0);
  EXPECT_EQ(c.scenario.samples(), 20000u);
  EXPECT_DOUBLE_EQ(c.scenario.reference.At(9.99), 0.0);
  EXPECT_DOUBLE_EQ(c.scenario.reference.At(10.0), 1.0);
  EXPECT_DOUBLE_EQ(c.scenario.reference.At(130.0), 1.0);
  EXPECT_DOUBLE_EQ(c.scenario.reference.At(199.0), 0.0);
  EXPECT_DOUBLE_EQ(c.scenario.payload.At(100.0), 0.2);
  EXPECT_EQ(c.controllers, PaperControllers());
  EXPECT_EQ(c.controllers.size(), 5u);  // mpc_lqg included: adaptive vs fixed model
  EXPECT_DOUBLE_EQ(c.Settings("pid_pid").Number("inner.kp"), -200.0);
  EXPECT_DOUBLE_EQ(PidCascadeSettings::Paper().inner.kp, -77.306);
  EXPECT_EQ(c.plant, PlantParameters{});
}

TEST(StudyConfigTest, OverridesApply) {
  const StudyConfig c = ParseStudyConfig(R"(
scenario:
  duration: 20
  plant: rigid
  reference: [[0, 0], [2, 0.5]]
  noise: {seed: 7, sigma_x: 0}
controllers: [pid_pid]
pid_pid:
  outer: {kp: 0.5}
)",
                                         "c.yaml");
  EXPECT_DOUBLE_EQ(c.scenario.duration, 20.0);
  EXPECT_EQ(c.scenario.plant, "rigid");
  EXPECT_EQ(c.scenario.noise.seed, 7u);
  EXPECT_DOUBLE_EQ(c.scenario.noise.sigma_x, 0.0);
  EXPECT_DOUBLE_EQ(c.scenario.noise.sigma_theta, 1e-3);
  EXPECT_EQ(c.controllers, std::vector<std::string>{"pid_pid"});
  EXPECT_DOUBLE_EQ(c.Settings("pid_pid").Number("outer.kp"), 0.5);
  EXPECT_DOUBLE_EQ(c.Settings("pid_pid").Number("outer.kd"),
                   DefaultSettings("pid_pid").Number("outer.kd"));
}

void ExpectInputError(const std::string& text, const std::string& field) {
  try {
    ParseStudyConfig(text, "bad.yaml");
    FAIL() << "expected InputError for " << text;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "bad.yaml");
    EXPECT_EQ(e.field(), field) << e.what();
  }
}

TEST(StudyConfigTest, BadInputNamesFileAndField) {
  ExpectInputError("scenario: {duraton: 3}", "scenario.duraton");
  ExpectInputError("scenario: {duration: -1}", "scenario");
  ExpectInputError("scenario: {ts: abc}", "scenario.ts");
  ExpectInputError("scenario: {initial_deg: [1, 2]}", "scenario.initial_deg");
  ExpectInputError("scenario: {reference: [[0, 0], [1]]}", "scenario.reference[1]");
  ExpectInputError("controllers: [pid_pid, nope]", "controllers[1]");
  ExpectInputError("controllers: [pid_pid, pid_pid]", "controllers");
  ExpectInputError("pid_pid: {inner: {kq: 1}}", "pid_pid.inner.kq");
  ExpectInputError("pid_pid: {inner: 3}", "pid_pid.inner");
  ExpectInputError("lqg_lqg: {inner: {q: [1, 2, 3]}}", "lqg_lqg.inner.q");
  ExpectInputError("lqg_lqg: {inner: {r: 0}}", "lqg_lqg.inner.r");
  ExpectInputError("pid_pid: {inner: {derivative_on_measurement: maybe}}",
                   "pid_pid.inner.derivative_on_measurement");
  ExpectInputError("ampc_lqg: {control_horizon: 20}", "ampc_lqg.control_horizon");
  ExpectInputError("ampc_lqg: {prediction_horizon: 2.5}", "ampc_lqg.prediction_horizon");
  ExpectInputError("ampc_lqg: {backend: simplex}", "ampc_lqg.backend");
  ExpectInputError("ampc_lqg: {formulation: stagewize}", "ampc_lqg.formulation");
  ExpectInputError("ampc_lqg: {rho_grid: [0.3, 0.2]}", "ampc_lqg.rho_grid");
  ExpectInputError("ampc_lqg: {outside_grid: extrapolate}", "ampc_lqg.outside_grid");
  ExpectInputError("mpc_lqg: {rho_grid: [0.2]}", "mpc_lqg.rho_grid");
  ExpectInputError("plant: {base_mas: 10}", "plant.base_mas");
  ExpectInputError("plant: {link_masses: [1, 1]}", "plant.link_lengths");
  ExpectInputError("plant: 3", "plant");
  ExpectInputError("scenario: [1, 2", "");
  EXPECT_THROW(LoadStudyConfig("/nonexistent/file.yaml"), InputError);
}

TEST(StudyConfigTest, ATypoIsAnsweredWithTheKeyItMeant) {
  try {
    ParseStudyConfig("pid_pid: {outer: {kd: 1, ki: 2, kpp: 3}}", "typo.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "pid_pid.outer.kpp");
    EXPECT_NE(std::string(e.what()).find("did you mean 'kp'?"), std::string::npos)
        << e.what();
  }
}

TEST(StudyConfigTest, PlantParametersArePartOfTheConfiguration) {
  // A three-link robot: the scenario needs three initial angles, one per link.
  const std::string plant =
      "plant: {link_masses: [1.5, 0.7, 0.3], link_lengths: [0.2, 0.2, 0.15], "
      "servo_kp: [140, 30], servo_kd: [7, 1.5], arm_setpoint_deg: [10, 5]}\n";
  ExpectInputError(plant, "scenario.initial_deg");
  const StudyConfig c =
      ParseStudyConfig(plant + "scenario: {initial_deg: [-8, 10, 5]}", "three.yaml");
  EXPECT_EQ(c.plant.num_links(), 3);
  EXPECT_DOUBLE_EQ(c.plant.rho(), 0.3);
  EXPECT_EQ(c.scenario.initial_deg, (std::vector<double>{-8, 10, 5}));
}

TEST(StudyConfigTest, WrittenYamlReadsBackToTheSameConfiguration) {
  StudyConfig c;
  c.plant.base_mass = 17.25;
  c.plant.arm_setpoint = {0.1, 0.2, 0.3};
  c.scenario.noise.seed = 12345678901234ull;
  c.scenario.payload.points = {{0, 0.05}, {30, 0.1}};
  c.controllers = {"mpc_lqg", "pid_pid"};
  ControllerSettings m = DefaultSettings("mpc_lqg");
  m.SetNumber("output_weight", 0.1 + 0.2);  // not a short decimal
  m.SetText("formulation", "stagewise");
  c.sections.insert_or_assign("mpc_lqg", m);
  const StudyConfig back = ParseStudyConfig(StudyConfigYaml(c), "written.yaml");
  EXPECT_TRUE(back == c) << StudyConfigYaml(c);
  EXPECT_EQ(StudyConfigYaml(back), StudyConfigYaml(c));
  EXPECT_EQ(back.Settings("mpc_lqg").Number("output_weight"), 0.1 + 0.2);
  EXPECT_EQ(back.plant.arm_setpoint, c.plant.arm_setpoint);
}

}  // namespace
}  // namespace ampc

namespace ampc {
namespace {

// The shipped configuration of the paper study documents the built-in defaults: loading
// it changes nothing.
// Section `simulation`: the plant's integration, checked, written and read back.
TEST(StudyConfigTest, SimulationSectionSetsTheIntegration) {
  EXPECT_EQ(ParseStudyConfig("", "e.yaml").integration, PlantIntegration{});
  const StudyConfig c = ParseStudyConfig(
      "simulation: {integrator: rk45, dt: 0.005, rtol: 1.0e-7}\n", "s.yaml");
  EXPECT_EQ(c.integration.integrator, IntegratorKind::kRk45);
  EXPECT_DOUBLE_EQ(c.integration.dt, 0.005);
  EXPECT_DOUBLE_EQ(c.integration.rtol, 1e-7);
  EXPECT_EQ(ParseStudyConfig(StudyConfigYaml(c), "back.yaml"), c);
  EXPECT_FALSE(ParseStudyConfig(StudyConfigYaml(c), "back.yaml") ==
               ParseStudyConfig("", "e.yaml"));
  for (const char* bad : {"simulation: {integrator: euler}\n", "simulation: {dt: 0.02}\n",
                          "simulation: {dt: -1}\n", "simulation: {rtol: 0}\n",
                          "simulation: {dtt: 0.001}\n"}) {
    try {
      ParseStudyConfig(bad, "s.yaml");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "s.yaml");
      EXPECT_EQ(e.field().rfind("simulation", 0), 0u) << e.what();
    }
  }
}

TEST(StudyConfigTest, ShippedPaperConfigEqualsTheDefaults) {
  const StudyConfig file =
      LoadStudyConfig(AMPC_SOURCE_DIR_FOR_TESTS "/studies/paper_study.yaml");
  const StudyConfig defaults;
  EXPECT_EQ(file.controllers, PaperControllers());
  // The whole parsed file: scenario, plant, the list and every section, field by field.
  EXPECT_TRUE(file == defaults);
  EXPECT_EQ(StudyConfigYaml(file), StudyConfigYaml(defaults));
  // The file states every section it documents.
  for (const std::string& name : PaperControllers()) {
    EXPECT_EQ(file.sections.count(name), 1u) << name;
  }
}

}  // namespace
}  // namespace ampc
