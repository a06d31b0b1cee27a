#include "ampc/studies/engine/study_engine.h"

#include <algorithm>

#include <mutex>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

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

std::vector<ControllerSamples> RunStudyOverSeeds(const StudyConfig& config,
                                                 const std::vector<std::uint64_t>& seeds,
                                                 int threads) {
  const std::size_t nc = config.controllers.size(), ns = seeds.size();
  std::vector<ControllerSamples> out(nc);
  for (std::size_t c = 0; c < nc; ++c) {
    out[c].name = config.controllers[c];
    out[c].runs.resize(ns);
  }
  tbb::task_arena arena(std::max(1, threads));
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, nc * ns, [&](std::size_t job) {
      const std::size_t c = job / ns, s = job % ns;
      Scenario scenario = config.scenario;
      scenario.noise.seed = seeds[s];
      RunMetrics& m = out[c].runs[s];
      try {
        m = RunController(config.Settings(out[c].name), scenario, config.plant,
                          config.integration)
                .metrics;
      } catch (const std::exception& e) {
        m = RunMetrics{};
        m.error = "noise seed " + std::to_string(seeds[s]) + ": " + e.what();
      }
    });
  });
  return out;
}

std::vector<StudyRun> RunStudy(const StudyConfig& config,
                               const std::function<void(const StudyRun&)>& on_done,
                               int threads, const QpCapture& capture) {
  std::vector<StudyRun> runs(config.controllers.size());
  std::mutex mutex;
  tbb::task_arena arena(std::max(1, threads));
  arena.execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, runs.size(), 1),
        [&](const tbb::blocked_range<std::size_t>& r) {
          for (std::size_t i = r.begin(); i != r.end(); ++i) {
            const std::string& name = config.controllers[i];
            runs[i] = {name, RunController(config.Settings(name), config.scenario,
                                           config.plant, config.integration, capture)};
            if (on_done) {
              const std::lock_guard<std::mutex> lock(mutex);
              on_done(runs[i]);
            }
          }
        },
        tbb::simple_partitioner());
  });
  return runs;
}

}  // namespace ampc
