#include "ampc/studies/controllers/lqg_cascade.h"

#include <memory>

#include "ampc/studies/controllers/builtin_controllers_internal.h"
#include "ampc/studies/controllers/cascade_design.h"

namespace ampc {

LqgCascade::LqgCascade(const LqgCascadeSettings& settings)
    : inner_(settings.inner_model, settings.ts, settings.inner),
      outer_(settings.outer_model, settings.ts, settings.outer) {}

CascadeOutput LqgCascade::Step(const CascadeMeasurement& m) {
  CascadeOutput out;
  out.theta_ref = outer_.Step(m.x_ref, m.x);
  out.torque = inner_.Step(out.theta_ref, m.theta);
  return out;
}

void LqgCascade::Reset() {
  inner_.Reset();
  outer_.Reset();
}

// The default position loop of the LQG-based cascades.
LqgLoopSettings DefaultLqgPositionLoop() {
  LqgLoopSettings s;
  s.q = Eigen::Vector2d(0.1, 1.0);
  s.qi = 0.01;
  s.r = 100.0;
  s.qn = Eigen::Vector2d(0.1, 0.1);
  s.rn = 1.0;
  return s;
}

// The row of lqg_lqg. The paper's Table 3 weights were tuned on another model in unstated
// units; on this plant they give an inner loop slower than the outer one and the robot
// falls within 5 s. The defaults keep the paper's input weight and covariances and scale
// the state weights so that the inner loop is fast (poles near −530, −10, −1.8 rad/s) and
// the outer loop slow (−0.28 ± 0.17j, −0.93 rad/s); studies/paper_study.yaml states both.
ControllerDefinition LqgLqgController() {
  ControllerDefinition d;
  d.name = "lqg_lqg";
  d.label = "LQG/LQG";
  d.description = "LQI + Kalman lean loop inside an LQI + Kalman position loop";
  LqgLoopSettings inner;
  inner.q = Eigen::Vector2d(1000.0, 10.0);
  inner.qi = 3000.0;
  inner.r = 1e-5;
  inner.qn = Eigen::Vector2d(1.0, 1.0);
  inner.rn = 1.0;
  AddLqgLoopFields("inner", inner, &d.settings);
  AddLqgLoopFields("outer", DefaultLqgPositionLoop(), &d.settings);
  d.settings.push_back(
      NumberSetting("theta_ref_limit", 0.35, "|θ_ref| bound, rad").Positive());
  d.settings.push_back(GreyBoxFileSetting());
  d.build = [](const ControllerSettings& s, const ControllerContext& c) {
    const DesignModels design = MakeDesignModels(c.plant, s.Text("lpv_file"));
    LqgCascadeSettings l;
    l.inner_model = design.inner;
    l.outer_model = design.outer;
    l.inner = LqgLoopFrom(s, "inner", c.torque_limit);
    l.outer = LqgLoopFrom(s, "outer", s.Number("theta_ref_limit"));
    l.ts = c.ts;
    return std::unique_ptr<CascadeController>(std::make_unique<LqgCascade>(l));
  };
  return d;
}

}  // namespace ampc
