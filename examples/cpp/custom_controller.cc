// A new controller in one file and one table row (docs/controllers.md): a lean PD inside
// a position P loop, registered with RegisterController, then run by the study engine on
// a short scenario beside the built-in LQG/LQG, its parameter space printed.
//
//   build/release/examples/cpp/custom_controller

#include <algorithm>
#include <iostream>
#include <memory>

#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/study_engine.h"

namespace {

class LeanPdCascade final : public ampc::CascadeController {
 public:
  LeanPdCascade(double kp, double kd, double position_gain, double limit, double ts)
      : kp_(kp), kd_(kd), position_gain_(position_gain), limit_(limit), ts_(ts) {}
  std::string_view name() const override { return "lean_pd"; }
  ampc::CascadeOutput Step(const ampc::CascadeMeasurement& m) override {
    ampc::CascadeOutput out;
    out.theta_ref = std::clamp(position_gain_ * (m.x_ref - m.x), -0.1, 0.1);
    const double e = out.theta_ref - m.theta;
    const double de = first_ ? 0.0 : (e - last_e_) / ts_;
    first_ = false;
    last_e_ = e;
    out.torque = std::clamp(kp_ * e + kd_ * de, -limit_, limit_);
    return out;
  }
  void Reset() override { first_ = true; }

 private:
  double kp_, kd_, position_gain_, limit_, ts_;
  bool first_ = true;
  double last_e_ = 0.0;
};

// The row: name, label, the fields of its configuration section (defaults, validity,
// search bounds for the autotuner) and the factory.
ampc::ControllerDefinition LeanPd() {
  ampc::ControllerDefinition d;
  d.name = "lean_pd";
  d.label = "Lean PD";
  d.description = "PD on the lean angle inside a P loop on the position";
  d.settings.push_back(
      ampc::NumberSetting("kp", -200.0, "lean gain, N·m/rad").Search(-2000, -20, true));
  d.settings.push_back(ampc::NumberSetting("kd", -20.0, "lean rate gain, N·m·s/rad")
                           .Search(-200, -2, true));
  d.settings.push_back(
      ampc::NumberSetting("position_gain", 0.0, "lean per position error, rad/m")
          .Search(0.0, 1.0));
  d.build = [](const ampc::ControllerSettings& s, const ampc::ControllerContext& c) {
    return std::unique_ptr<ampc::CascadeController>(std::make_unique<LeanPdCascade>(
        s.Number("kp"), s.Number("kd"), s.Number("position_gain"), c.torque_limit, c.ts));
  };
  return d;
}

}  // namespace

int main() {
  ampc::RegisterController(LeanPd());

  const ampc::ParameterSpace space =
      ampc::DefaultSettings("lean_pd").definition().parameter_space();
  for (const ampc::Parameter& p : space.parameters()) {
    std::cout << "parameter " << p.name << ": default " << p.default_value << " in ["
              << p.lower << ", " << p.upper << "]" << (p.log_scale ? " (log)" : "")
              << "\n";
  }

  ampc::Scenario scenario = ampc::PaperScenario();
  scenario.duration = 10.0;
  scenario.plant = "rigid";
  scenario.initial_deg = {-5.0, 10.0, 10.0, 10.0};
  scenario.reference.points = {{0.0, 0.0}};
  scenario.payload.points = {{0.0, 0.0}};
  const ampc::PlantParameters plant;
  for (const char* name : {"lean_pd", "lqg_lqg"}) {
    const ampc::ClosedLoopResult run =
        ampc::RunController(ampc::DefaultSettings(name), scenario, plant);
    std::cout << name << ": IAE_theta " << run.metrics.iae_theta << " rad·s, ISCI "
              << run.metrics.isci << ", fell " << (run.metrics.fell ? "yes" : "no")
              << "\n";
    if (run.metrics.fell) return 1;
  }
  return 0;
}
