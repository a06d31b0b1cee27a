#include "ampc/studies/study_engine.h"

namespace ampc {

ClosedLoopResult RunController(const ControllerSettings& controller,
                               const Scenario& scenario, const PlantParameters& plant,
                               const PlantIntegration& integration) {
  ControllerContext context;
  context.plant = plant;
  context.ts = scenario.ts;
  context.torque_limit = scenario.torque_limit;
  const std::unique_ptr<CascadeController> c = controller.Build(context);
  return RunClosedLoop(plant, scenario, *c, integration);
}

std::vector<StudyRun> RunStudy(const StudyConfig& config,
                               const std::function<void(const StudyRun&)>& on_done) {
  std::vector<StudyRun> runs;
  runs.reserve(config.controllers.size());
  for (const std::string& name : config.controllers) {
    runs.push_back(
        {name, RunController(config.Settings(name), config.scenario, config.plant)});
    if (on_done) on_done(runs.back());
  }
  return runs;
}

}  // namespace ampc
