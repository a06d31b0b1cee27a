// Wall time of tuning all five cascades of the paper study with the default budget (500
// evaluations each, DIRECT-L then BOBYQA, on the rigid plant over the 200 s `paper`
// scenario), the cascades tuned in parallel on `threads` threads, as `ampc study fair`
// does. One iteration is minutes long:
//   build/release/bench/bench_autotune --benchmark_filter=BM_TuneAllFive/2
#include <benchmark/benchmark.h>

#include <filesystem>
#include <optional>
#include <vector>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/tuning/autotune.h"

namespace {

void BM_TuneAllFive(benchmark::State& state) {
  const ampc::StudyConfig config;
  const int threads = static_cast<int>(state.range(0));
  const auto dir = std::filesystem::temp_directory_path() / "ampc_bench_autotune";
  for (auto _ : state) {
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    std::vector<double> tuned(config.controllers.size());
    tbb::task_arena arena(threads);
    arena.execute([&] {
      tbb::parallel_for(std::size_t{0}, config.controllers.size(), [&](std::size_t i) {
        ampc::AutotuneOptions o;
        o.controller = config.controllers[i];
        o.log = dir / (o.controller + ".csv");
        tuned[i] = ampc::Autotune(config, o).tuned_cost;
      });
    });
    benchmark::DoNotOptimize(tuned.data());
  }
  state.counters["evaluations"] =
      static_cast<double>(config.tuning.budget * config.controllers.size());
  std::filesystem::remove_all(dir);
}

BENCHMARK(BM_TuneAllFive)
    ->Arg(1)
    ->Arg(2)
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kSecond);

}  // namespace
