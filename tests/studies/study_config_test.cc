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

namespace ampc {
namespace {

// The shipped configuration of the paper study documents the built-in defaults: loading
// it changes nothing.
TEST(StudyConfigTest, ShippedPaperConfigEqualsTheDefaults) {
  const StudyConfig file =
      LoadStudyConfig(AMPC_SOURCE_DIR_FOR_TESTS "/studies/paper_study.yaml");
  const StudyConfig defaults;
  EXPECT_EQ(file.controllers, (std::vector<std::string>{"pid_pid", "lqg_lqg", "fbl_lqg",
                                                        "ampc_lqg", "mpc_lqg"}));
  EXPECT_DOUBLE_EQ(file.scenario.duration, defaults.scenario.duration);
  EXPECT_DOUBLE_EQ(file.pid_pid.inner.kp, defaults.pid_pid.inner.kp);
  EXPECT_DOUBLE_EQ(file.pid_pid.inner.ki, defaults.pid_pid.inner.ki);
  EXPECT_DOUBLE_EQ(file.pid_pid.inner.kd, defaults.pid_pid.inner.kd);
  EXPECT_DOUBLE_EQ(file.pid_pid.outer.kp, defaults.pid_pid.outer.kp);
  EXPECT_DOUBLE_EQ(file.pid_pid.outer.ki, defaults.pid_pid.outer.ki);
  EXPECT_DOUBLE_EQ(file.pid_pid.outer.kd, defaults.pid_pid.outer.kd);
  for (const auto* loops : {&file.lqg_lqg}) {
    EXPECT_EQ(loops->inner.q, defaults.lqg_lqg.inner.q);
    EXPECT_DOUBLE_EQ(loops->inner.qi, defaults.lqg_lqg.inner.qi);
    EXPECT_DOUBLE_EQ(loops->inner.r, defaults.lqg_lqg.inner.r);
    EXPECT_EQ(loops->outer.q, defaults.lqg_lqg.outer.q);
    EXPECT_DOUBLE_EQ(loops->outer.qi, defaults.lqg_lqg.outer.qi);
    EXPECT_DOUBLE_EQ(loops->outer.r, defaults.lqg_lqg.outer.r);
  }
  EXPECT_DOUBLE_EQ(file.fbl_lqg.k, defaults.fbl_lqg.k);
  EXPECT_DOUBLE_EQ(file.fbl_lqg.alpha, defaults.fbl_lqg.alpha);
  EXPECT_EQ(file.fbl_lqg.qn, defaults.fbl_lqg.qn);
  EXPECT_DOUBLE_EQ(file.fbl_lqg.rn, defaults.fbl_lqg.rn);
  for (const auto* m : {&file.ampc_lqg, &file.mpc_lqg}) {
    EXPECT_DOUBLE_EQ(m->output_weight, defaults.ampc_lqg.output_weight);
    EXPECT_DOUBLE_EQ(m->input_rate_weight, defaults.ampc_lqg.input_rate_weight);
    EXPECT_DOUBLE_EQ(m->qp_tolerance, defaults.ampc_lqg.qp_tolerance);
    EXPECT_EQ(m->backend, defaults.ampc_lqg.backend);
    EXPECT_EQ(m->outer.q, defaults.ampc_lqg.outer.q);
  }
}

}  // namespace
}  // namespace ampc
