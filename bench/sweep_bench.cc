// Sweep throughput: `ampc sweep` of 20 paper-length runs (4 Monte Carlo draws of ±10 %
// plant uncertainty with noise × the five cascades, 200 s each on the full plant) on 1
// and 2 threads and on 2 MPI ranks of 1 thread each, the command timed whole (start-up,
// writing the table and summary included; no figures). items_per_second is runs per
// second; parallel efficiency = rate(2) / (2 · rate(1)) in the same run.
// BM_SweepStartup times the same commands on a sweep of one 0.1 s run: the fixed cost
// of starting (mpirun's launch and MPI_Init included), to tell it from the runs':
//   build/release/bench/bench_sweep --benchmark_repetitions=3
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

namespace fs = std::filesystem;

constexpr int kRuns = 20;

fs::path Folder() { return fs::temp_directory_path() / "ampc_bench_sweep"; }

fs::path TinySweepFile() {
  fs::create_directories(Folder());
  const fs::path f = Folder() / "tiny.yaml";
  std::ofstream(f) << "base: {scenario: {duration: 0.1, plant: rigid}}\n"
                      "controllers: [pid_pid]\n"
                      "grid: {scenario.ts: [0.01]}\n";
  return f;
}

fs::path SweepFile() {
  fs::create_directories(Folder());
  const fs::path f = Folder() / "sweep.yaml";
  std::ofstream(f) << "base:\n"
                      "  simulation: {dt: 0.0005}\n"
                      "  ampc_lqg: {outside_grid: clamp}\n"
                      "monte_carlo: {draws: 4, seed: 1, noise_seeds: true,\n"
                      "  plant: {base_mass: 0.1, link_masses: 0.1, link_lengths: 0.1}}\n";
  return f;
}

// range(0): processes (MPI ranks when > 1, or one process), range(1): threads each.
void RunSweepCommand(benchmark::State& state, const fs::path& config, int runs) {
  const int ranks = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const fs::path out = Folder() / "out";
  std::string cmd = std::string(AMPC_EXE) + " sweep --quiet --no-figures --config " +
                    config.string() + " --threads " + std::to_string(threads) +
                    " --out " + out.string();
  if (ranks > 1) {
    cmd = "mpirun --allow-run-as-root --oversubscribe -n " + std::to_string(ranks) + " " +
          cmd + " > /dev/null 2>&1";
  }
  for (auto _ : state) {
    state.PauseTiming();
    fs::remove_all(out);
    state.ResumeTiming();
    if (std::system(cmd.c_str()) != 0) {
      state.SkipWithError(("failed: " + cmd).c_str());
      break;
    }
  }
  state.SetItemsProcessed(state.iterations() * runs);
  state.counters["processes"] = ranks;
  state.counters["threads"] = threads;
}

void BM_SweepCommand(benchmark::State& state) {
  RunSweepCommand(state, SweepFile(), kRuns);
}
void BM_SweepStartup(benchmark::State& state) {
  RunSweepCommand(state, TinySweepFile(), 1);
}

BENCHMARK(BM_SweepStartup)
    ->ArgNames({"ranks", "threads"})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Iterations(3)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_SweepCommand)
    ->ArgNames({"ranks", "threads"})
    ->Args({1, 1})
    ->Args({1, 2})
    ->Args({2, 1})
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

}  // namespace
