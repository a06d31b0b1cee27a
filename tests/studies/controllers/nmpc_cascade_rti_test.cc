// nmpc_lqg's real-time iteration through the stage-wise QP (core/mpc/nmpc_rti.h) on the
// full plant: its moves against the sparse form's (`rti_qp: sparse`, the RTI before the
// stage-wise QP) over the paper scenario's first seconds, on every QP backend and every
// engine of ipm, Riccati included.

#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "ampc/common/input_error.h"
#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/engine/scenario.h"
#include "ampc/studies/engine/study_engine.h"

namespace ampc {
namespace {

// The paper scenario's first 3 s (the recovery from the −10° start: the run's largest
// moves, the torque up to ~6 N·m), closed loop each, the QPs solved to 1e-9: the
// stage-wise RTI's torque within 1e-6 N·m of the sparse form's on active_set at every
// sample. (At the default rti_tolerance 1e-6 both forms are solutions to that
// tolerance and differ by up to ~1e-5 N·m, the sparse form on active_set from itself on
// the other backends by as much; bench/RESULTS.md.)
TEST(NmpcCascadeRtiTest, StagewiseMovesAreThoseOfTheSparseRtiOnEveryBackend) {
  Scenario scenario = PaperScenario();
  scenario.duration = 3.0;
  ControllerSettings sparse = DefaultSettings("nmpc_lqg");
  sparse.SetText("solver", "rti");
  sparse.SetText("rti_qp", "sparse");
  sparse.SetNumber("rti_tolerance", 1e-9);
  const ClosedLoopResult a = RunController(sparse, scenario, PlantParameters{});
  ASSERT_FALSE(a.metrics.fell);
  double peak = 0.0;
  for (const ClosedLoopRow& row : a.rows) peak = std::max(peak, std::abs(row.u));
  EXPECT_GT(peak, 1.0);  // the comparison has moves to compare
  std::vector<std::pair<std::string, std::string>> cases;
  for (const QpSolverInfo& info : ListQpSolvers()) {
    if (!info.available) continue;
    if (info.id == "ipm") {
      for (const char* e : {"auto", "kkt", "normal", "dense", "riccati"}) {
        cases.emplace_back(info.id, e);
      }
    } else {
      cases.emplace_back(info.id, "auto");
    }
  }
  for (const auto& [backend, engine] : cases) {
    SCOPED_TRACE(backend + " / " + engine);
    ControllerSettings stage = DefaultSettings("nmpc_lqg");
    stage.SetText("solver", "rti");
    stage.SetText("rti_backend", backend);
    stage.SetText("rti_ipm_engine", engine);
    stage.SetNumber("rti_tolerance", 1e-9);
    const ClosedLoopResult b = RunController(stage, scenario, PlantParameters{});
    ASSERT_FALSE(b.metrics.fell);
    ASSERT_EQ(a.rows.size(), b.rows.size());
    double worst = 0.0;
    for (std::size_t k = 0; k < a.rows.size(); ++k) {
      worst = std::max(worst, std::abs(a.rows[k].u - b.rows[k].u));
    }
    EXPECT_LT(worst, 1e-6);
    EXPECT_EQ(b.metrics.fallbacks, 0u);
    std::cout << "[ measured ] " << backend << " / " << engine << ": max |Δu| " << worst
              << " N·m\n";
  }
}

// The settings name the forms and the engines, and refuse others.
TEST(NmpcCascadeRtiTest, SettingsNameTheQpFormAndTheIpmEngine) {
  ControllerSettings s = DefaultSettings("nmpc_lqg");
  EXPECT_EQ(s.Text("rti_qp"), "stagewise");
  EXPECT_EQ(s.Text("rti_ipm_engine"), "auto");
  EXPECT_THROW(s.SetText("rti_qp", "dense"), InputError);
  EXPECT_THROW(s.SetText("rti_ipm_engine", "lu"), InputError);
  s.SetText("solver", "rti");
  s.SetText("rti_backend", "ipm");
  s.SetText("rti_ipm_engine", "riccati");
  EXPECT_NE(s.Build(ControllerContext{}), nullptr);
  // The sparse QP has no stages: the Riccati engine cannot take it.
  s.SetText("rti_qp", "sparse");
  EXPECT_THROW(s.Build(ControllerContext{}), InputError);
}

}  // namespace
}  // namespace ampc
