#include "ampc/studies/study_config.h"

#include <gtest/gtest.h>

#include "ampc/solvers/input_error.h"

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
  EXPECT_EQ(c.controllers.size(), 4u);
  EXPECT_DOUBLE_EQ(c.pid_pid.inner.kp, StudyPidSettings().inner.kp);
  EXPECT_DOUBLE_EQ(PidCascadeSettings::Paper().inner.kp, -77.306);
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
  EXPECT_DOUBLE_EQ(c.pid_pid.outer.kp, 0.5);
  EXPECT_DOUBLE_EQ(c.pid_pid.outer.kd, StudyPidSettings().outer.kd);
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
  ExpectInputError("scenario: [1, 2", "");
  EXPECT_THROW(LoadStudyConfig("/nonexistent/file.yaml"), InputError);
}

}  // namespace
}  // namespace ampc
