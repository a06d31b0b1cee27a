#include "ampc/studies/experiments/excitation_experiment.h"

#include <cmath>
#include <memory>
#include <utility>

namespace ampc {

ClosedLoopResult RunExcitationExperiment(const ControllerSettings& controller,
                                         Scenario scenario, const PlantParameters& plant,
                                         const ExcitationExperiment& excitation,
                                         const PlantIntegration& integration,
                                         const QpCapture& capture) {
  const double ts = scenario.ts;
  const int n = static_cast<int>(std::lround(scenario.duration / ts)) + 1;
  if (excitation.reference.kind != ExcitationKind::kNone) {
    scenario.reference = AddToSchedule(scenario.reference,
                                       ExcitationSignal(excitation.reference, n, ts), ts);
  }
  scenario.Validate();
  ControllerContext context;
  context.plant = plant;
  context.ts = ts;
  context.torque_limit = scenario.torque_limit;
  std::unique_ptr<CascadeController> c = controller.Build(context);
  if (excitation.torque.kind != ExcitationKind::kNone) {
    c = WithTorqueExcitation(std::move(c), ExcitationSignal(excitation.torque, n, ts), ts,
                             scenario.torque_limit);
  }
  return RunClosedLoop(plant, scenario, *c, integration, capture);
}

}  // namespace ampc
