#include "ampc/studies/engine/study_engine.h"

#include <mutex>

#include "ampc/studies/sweeps/job_runner.h"

namespace ampc {

ClosedLoopResult RunController(const ControllerSettings& controller,
                               const Scenario& scenario, const PlantParameters& plant,
                               const PlantIntegration& integration,
                               const QpCapture& capture) {
  return RunController(controller, scenario, plant, plant, integration, capture);
}

ClosedLoopResult RunController(const ControllerSettings& controller,
                               const Scenario& scenario, const PlantParameters& design,
                               const PlantParameters& simulated,
                               const PlantIntegration& integration,
                               const QpCapture& capture) {
  ControllerContext context;
  context.plant = design;
  context.ts = scenario.ts;
  context.torque_limit = scenario.torque_limit;
  const std::unique_ptr<CascadeController> c = controller.Build(context);
  return RunClosedLoop(simulated, scenario, *c, integration, capture);
}

PlantParameters SeedPlant(const StudyConfig& config, std::uint64_t seed) {
  return DrawPlant(config.plant, config.uncertainty.plant, seed, 0);
}

std::vector<ControllerSamples> RunStudyOverSeeds(const StudyConfig& config,
                                                 const std::vector<std::uint64_t>& seeds,
                                                 int threads) {
  const std::size_t nc = config.controllers.size(), ns = seeds.size();
  std::vector<ControllerSamples> out(nc);
  for (std::size_t c = 0; c < nc; ++c) {
    out[c].name = config.controllers[c];
    out[c].runs.resize(ns);
  }
  ForEachJob(nc * ns, threads, [&](std::size_t job) {
    const std::size_t c = job / ns, s = job % ns;
    Scenario scenario = config.scenario;
    scenario.noise.seed = seeds[s];
    RunMetrics& m = out[c].runs[s];
    try {
      const PlantParameters simulated = SeedPlant(config, seeds[s]);
      if (!config.uncertainty.plant.empty()) {
        CheckRk4Stable(simulated, scenario, config.integration);
      }
      m = RunController(config.Settings(out[c].name), scenario, config.plant, simulated,
                        config.integration)
              .metrics;
    } catch (const std::exception& e) {
      m = RunMetrics{};
      m.error = "noise seed " + std::to_string(seeds[s]) + ": " + e.what();
    }
  });
  return out;
}

std::vector<StudyRun> RunStudy(const StudyConfig& config,
                               const std::function<void(const StudyRun&)>& on_done,
                               int threads, const QpCapture& capture) {
  std::mutex mutex;
  return RunJobs<StudyRun>(config.controllers.size(), threads, [&](std::size_t i) {
    const std::string& name = config.controllers[i];
    StudyRun run{name, RunController(config.Settings(name), config.scenario, config.plant,
                                     config.integration, capture)};
    if (on_done) {
      const std::lock_guard<std::mutex> lock(mutex);
      on_done(run);
    }
    return run;
  });
}

}  // namespace ampc
