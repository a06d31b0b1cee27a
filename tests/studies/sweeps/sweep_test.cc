#include "ampc/studies/sweeps/sweep.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "ampc/common/input_error.h"
#include "support/read_text.h"
#include "support/run_ampc.h"

namespace {

namespace fs = std::filesystem;
using ampc::InputError;
using ampc::MakeSweepJob;
using ampc::ParseSweepSpec;
using ampc::SweepSpec;

fs::path Scratch(const std::string& name) {
  return fs::path(::testing::TempDir()) / ("ampc_sweep_" + name);
}

using ampc::testing::ReadText;

// A small sweep: 2 s on the rigid plant, two cascades, a 2 × 2 grid whose −40° cells
// fall, and 3 Monte Carlo draws.
const char* kSmallSweep =
    "base:\n"
    "  scenario: {duration: 2, plant: rigid, reference: [[0, 0], [0.5, 0.2]],\n"
    "             payload: [[0, 0], [1, 0.2]]}\n"
    "controllers: [pid_pid, lqg_lqg]\n"
    "grid:\n"
    "  scenario.initial_deg.0: [-5, -40]\n"
    "  scenario.payload.1.1: [0.0, 0.5]\n"
    "monte_carlo: {draws: 3, seed: 4, noise_seeds: true,\n"
    "              plant: {link_masses: 0.1, link_lengths: 0.1}}\n";

SweepSpec Small() { return ParseSweepSpec(kSmallSweep, "small.yaml"); }

// The error names the file and the key, with a suggestion for a near miss.
void ExpectInputError(const std::string& text, const std::string& needle) {
  try {
    ParseSweepSpec(text, "bad.yaml");
    ADD_FAILURE() << "accepted: " << text;
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.yaml"), std::string::npos) << what;
    EXPECT_NE(what.find(needle), std::string::npos) << what;
  }
}

TEST(SweepSpecTest, RejectsBadFilesNamingTheKey) {
  ExpectInputError("grdi: {scenario.ts: [0.01]}\n", "did you mean 'grid'");
  ExpectInputError("controllers: [pid_pid]\n", "needs a grid");
  ExpectInputError("grid: {scenario.nope: [1]}\n", "grid.scenario.nope");
  ExpectInputError("grid: {scenario.initial_deg.7: [1]}\n", "no such key");
  ExpectInputError("grid: {scenario.ts: []}\n", "non-empty list");
  ExpectInputError("grid: {scenario.ts: [0.01, 0.01]}\n", "listed twice");
  ExpectInputError("grid: {scenario.torque_limit: [10, -1]}\n", "torque_limit = -1");
  ExpectInputError("grid: {ampc_lqg.control_horizon: [50]}\n", "control_horizon");
  ExpectInputError("grid: {controllers.0: [pid_pid]}\n", "rows of a sweep");
  ExpectInputError("controllers: [pid_pid, nope]\ngrid: {scenario.ts: [0.01]}\n", "nope");
  ExpectInputError("monte_carlo: {draws: 0}\n", "monte_carlo.draws");
  ExpectInputError("monte_carlo: {draws: 2, plant: {link_masess: 0.1}}\n",
                   "did you mean 'link_masses'");
  ExpectInputError("monte_carlo: {draws: 2, plant: {base_mass: 1.5}}\n", "[0, 1)");
  ExpectInputError("base: no_such_file.yaml\ngrid: {scenario.ts: [0.01]}\n", "base");
  ExpectInputError("grid: [1, 2\n", "not valid YAML");
}

TEST(SweepSpecTest, JobsFollowTheGridAndTheDraws) {
  const SweepSpec spec = Small();
  EXPECT_EQ(spec.cells(), 4u);
  EXPECT_EQ(spec.draws(), 3u);
  EXPECT_EQ(spec.runs(), 24u);
  // Cell-major, the last axis fastest: job 7 is cell 2 (−40°, 0.0 kg), draw 1.
  const ampc::SweepJob job = MakeSweepJob(spec, 7);
  EXPECT_EQ(job.cell, 2u);
  EXPECT_EQ(job.draw, 1u);
  ASSERT_EQ(job.values.size(), 2u);
  EXPECT_EQ(job.values[0], "-40");
  EXPECT_EQ(job.values[1], "0.0");
  EXPECT_EQ(job.config.scenario.initial_deg[0], -40.0);
  EXPECT_EQ(job.config.scenario.payload.points[1].second, 0.0);
  EXPECT_EQ(job.config.scenario.noise.seed, spec.base.scenario.noise.seed + 1);
  // The draw perturbs the simulated plant within the spread; the design stays nominal.
  EXPECT_EQ(job.config.plant, spec.base.plant);
  bool any_change = false;
  for (std::size_t i = 0; i < job.simulated.link_masses.size(); ++i) {
    const double r = job.simulated.link_masses[i] / spec.base.plant.link_masses[i];
    EXPECT_GE(r, 0.9);
    EXPECT_LE(r, 1.1);
    any_change = any_change || r != 1.0;
  }
  EXPECT_TRUE(any_change);
  EXPECT_EQ(job.simulated.base_mass, spec.base.plant.base_mass);  // not in the spread
  // The same draw every time; another draw differs.
  EXPECT_EQ(MakeSweepJob(spec, 7).simulated, job.simulated);
  EXPECT_NE(MakeSweepJob(spec, 8).simulated, job.simulated);
}

TEST(SweepSpecTest, WrittenSweepReadsBackToTheSame) {
  const SweepSpec spec = Small();
  const std::string yaml = ampc::SweepSpecYaml(spec);
  const SweepSpec back = ParseSweepSpec(yaml, "sweep.yaml");
  EXPECT_EQ(ampc::SweepSpecYaml(back), yaml);
  EXPECT_EQ(back.runs(), spec.runs());
}

// Every section of the configuration is an axis, the plant's integration included.
TEST(SweepTest, TheIntegrationIsAnAxisToo) {
  const SweepSpec spec = ParseSweepSpec(
      "base: {scenario: {duration: 1, plant: rigid}}\n"
      "controllers: [lqg_lqg]\n"
      "grid: {simulation.dt: [0.001, 0.0025]}\n",
      "dt.yaml");
  EXPECT_EQ(MakeSweepJob(spec, 1).config.integration.dt, 0.0025);
  const std::string a = ampc::SweepRow(spec, 0), b = ampc::SweepRow(spec, 1);
  EXPECT_NE(a.substr(a.find("lqg_lqg")), b.substr(b.find("lqg_lqg")));
}

// Falls and failures are rows of data; the summary counts them.
TEST(SweepTest, FallsAndFailuresAreRows) {
  const SweepSpec spec = ParseSweepSpec(
      "base: {scenario: {duration: 2, plant: rigid, payload: [[0, 0], [1, 0.2]]}}\n"
      "controllers: [lqg_lqg, ampc_lqg]\n"
      "grid: {scenario.initial_deg.0: [-5, -40], scenario.payload.1.1: [0.2, 2.0]}\n",
      "falls.yaml");
  std::vector<std::string> rows;
  for (std::size_t r = 0; r < spec.runs(); ++r) rows.push_back(ampc::SweepRow(spec, r));
  const auto columns = ampc::SweepColumns(spec);
  ASSERT_EQ(columns[0], "job");
  ASSERT_EQ(columns.back(), "error");
  // −5°: LQG completes; −40°: it falls; ρ = 2 kg is outside the AMPC's grid: an error.
  EXPECT_NE(rows[0].find(",false,"), std::string::npos) << rows[0];  // job 0 lqg
  EXPECT_NE(rows[4].find(",true,"), std::string::npos) << rows[4];   // job 2 lqg
  EXPECT_NE(rows[3].find("outside"), std::string::npos) << rows[3];  // job 1 ampc
  const auto summary = nlohmann::json::parse(ampc::SweepSummaryJson(spec, rows));
  EXPECT_EQ(summary["overall"]["lqg_lqg"]["runs"], 4);
  EXPECT_EQ(summary["overall"]["lqg_lqg"]["failed"], 0);
  EXPECT_GE(summary["overall"]["lqg_lqg"]["falls"], 1);
  EXPECT_GE(summary["overall"]["ampc_lqg"]["failed"], 1);
  // Cell 0 (−5°, 0.2 kg): both complete, one value each.
  EXPECT_EQ(summary["cells"][0]["controllers"]["lqg_lqg"]["fall_rate"], 0.0);
  EXPECT_EQ(summary["cells"][0]["controllers"]["lqg_lqg"]["metrics"]["iae_x"]["n"], 1);
}

// The same sweep on 1 and 2 threads, and killed part-way then resumed: the same bytes.
TEST(SweepTest, ResultsDoNotDependOnThreadsOrInterruption) {
  const SweepSpec spec = Small();
  const fs::path a = Scratch("t1"), b = Scratch("t2"), c = Scratch("resumed");
  for (const fs::path& p : {a, b, c}) {
    fs::remove_all(p);
    fs::remove_all(p.string() + ".partial");
  }
  ampc::SweepOptions o;
  o.figures = false;
  o.out = a;
  const auto one = ampc::MakeThreadRunner(1);
  const auto two = ampc::MakeThreadRunner(2);
  EXPECT_EQ(ampc::RunSweep(spec, *one, o).runs, 24u);
  o.out = b;
  ampc::RunSweep(spec, *two, o);
  EXPECT_EQ(ReadText(a / "results.csv"), ReadText(b / "results.csv"));
  EXPECT_EQ(ReadText(a / "summary.json"), ReadText(b / "summary.json"));
  EXPECT_FALSE(fs::exists(b.string() + ".partial"));
  // An interrupted run: the folder as a kill leaves it, some rows (out of order) and a
  // cut line.
  const std::string all = ReadText(a / "results.csv");
  std::istringstream lines(all);
  std::vector<std::string> rows;
  for (std::string line; std::getline(lines, line);) rows.push_back(line);
  fs::create_directory(c.string() + ".partial");
  std::ofstream(c.string() + ".partial/sweep.yaml", std::ios::binary)
      << ampc::SweepSpecYaml(spec);
  std::ofstream(c.string() + ".partial/results.csv", std::ios::binary)
      << rows[0] << "\n"
      << rows[9] << "\n"
      << rows[3] << "\n"
      << rows[5].substr(0, 20);
  o.out = c;
  EXPECT_THROW(ampc::RunSweep(spec, *two, o), InputError);  // not without --resume
  o.resume = true;
  const ampc::SweepOutcome r = ampc::RunSweep(spec, *two, o);
  EXPECT_EQ(r.reused, 2u);
  EXPECT_EQ(ReadText(c / "results.csv"), all);
  EXPECT_EQ(ReadText(c / "summary.json"), ReadText(a / "summary.json"));
  // A finished folder is never written into.
  EXPECT_THROW(ampc::RunSweep(spec, *two, o), InputError);
  o.resume = false;
  EXPECT_THROW(ampc::RunSweep(spec, *two, o), InputError);
}

// The command: errors are exit 2 naming the file; SIGKILL part-way then --resume gives
// the uninterrupted table; under mpirun -n 2 the same bytes as on threads.
TEST(SweepCliTest, KilledResumedAndMpiRunsGiveTheSameTable) {
  const fs::path cfg = Scratch("cli.yaml");
  std::ofstream(cfg) << kSmallSweep;
  const fs::path a = Scratch("cli_a"), b = Scratch("cli_b"), m = Scratch("cli_mpi");
  for (const fs::path& p : {a, b, m, fs::path(a.string() + "_long")}) {
    fs::remove_all(p);
    fs::remove_all(p.string() + ".partial");
  }
  const std::string args = "sweep --quiet --no-figures --config " + cfg.string();
  std::string out;
  ASSERT_EQ(ampc::testing::RunAmpcExe(args + " --threads 2 --out " + a.string(), &out), 0)
      << out;
  EXPECT_EQ(ampc::testing::RunAmpcExe(args + " --out " + a.string(), &out), 2);
  EXPECT_NE(out.find(a.string()), std::string::npos) << out;
  // Killed part-way (a longer sweep on one thread: the kill comes while it runs), then
  // resumed: the table of an uninterrupted run.
  std::string long_sweep = kSmallSweep;
  long_sweep.replace(long_sweep.find("duration: 2, plant: rigid"), 25,
                     "duration: 150, plant: full");
  const fs::path long_cfg = Scratch("cli_long.yaml");
  std::ofstream(long_cfg) << long_sweep;
  const std::string long_args =
      "sweep --quiet --no-figures --config " + long_cfg.string();
  ASSERT_EQ(ampc::testing::RunAmpcExe(
                long_args + " --threads 2 --out " + a.string() + "_long", &out),
            0)
      << out;
  fs::remove_all(b);
  fs::remove_all(b.string() + ".partial");
  const std::string kill = "timeout -s KILL 1 " + std::string(AMPC_EXE) + " " +
                           long_args + " --threads 1 --out " + b.string() +
                           " > /dev/null 2>&1";
  EXPECT_NE(std::system(kill.c_str()), 0);
  ASSERT_TRUE(fs::exists(b.string() + ".partial/results.csv"));
  EXPECT_FALSE(fs::exists(b));
  EXPECT_EQ(ampc::testing::RunAmpcExe(long_args + " --out " + b.string(), &out), 2);
  EXPECT_NE(out.find("--resume"), std::string::npos) << out;
  ASSERT_EQ(ampc::testing::RunAmpcExe(long_args + " --resume --out " + b.string(), &out),
            0)
      << out;
  EXPECT_EQ(ReadText(a.string() + "_long/results.csv"), ReadText(b / "results.csv"));
  EXPECT_EQ(ReadText(a.string() + "_long/summary.json"), ReadText(b / "summary.json"));
  // SIGTERM part-way: exit 143, the finished rows kept, told how to continue; resumed,
  // the same table again.
  fs::remove_all(b);
  const std::string term = "timeout --foreground --preserve-status -s TERM 1 " +
                           std::string(AMPC_EXE) + " " + long_args +
                           " --threads 1 --out " + b.string() + " 2>&1";
  std::FILE* p = popen(term.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string said;
  char chunk[4096];
  while (std::size_t n = std::fread(chunk, 1, sizeof chunk, p)) said.append(chunk, n);
  const int term_status = pclose(p);
  ASSERT_TRUE(WIFEXITED(term_status)) << said;
  EXPECT_EQ(WEXITSTATUS(term_status), 143) << said;
  EXPECT_NE(said.find("--resume"), std::string::npos) << said;
  ASSERT_TRUE(fs::exists(b.string() + ".partial/results.csv"));
  ASSERT_EQ(ampc::testing::RunAmpcExe(long_args + " --resume --out " + b.string(), &out),
            0)
      << out;
  EXPECT_EQ(ReadText(a.string() + "_long/results.csv"), ReadText(b / "results.csv"));

  const fs::path bad = Scratch("bad.yaml");
  std::ofstream(bad) << "grid: {scenario.torque_limti: [1]}\n";
  EXPECT_EQ(
      ampc::testing::RunAmpcExe(
          "sweep --config " + bad.string() + " --out " + Scratch("never").string(), &out),
      2);
  EXPECT_NE(out.find("grid.scenario.torque_limti"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(Scratch("never")));
  EXPECT_FALSE(fs::exists(Scratch("never").string() + ".partial"));

  if (!ampc::MpiAvailable()) {
    EXPECT_EQ(ampc::testing::RunAmpcExe(args + " --mpi --out " + m.string(), &out), 2);
    EXPECT_NE(out.find("without MPI"), std::string::npos) << out;
    GTEST_SKIP() << "this build has no MPI: the mpirun case is not run";
  }
#if defined(__SANITIZE_ADDRESS__)
  // OpenMPI's own allocations at exit (and its memory hooks) trip AddressSanitizer's
  // leak check in the ranks: the MPI case runs in the release suite of CI instead.
  GTEST_SKIP() << "mpirun under AddressSanitizer: run by the release suite";
#endif
  const std::string mpirun = "mpirun --allow-run-as-root --oversubscribe -n 2 " +
                             std::string(AMPC_EXE) + " " + args + " --out " + m.string() +
                             " 2>&1";
  std::FILE* pipe = popen(mpirun.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  char buf[4096];
  out.clear();
  while (std::size_t n = std::fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
  ASSERT_EQ(pclose(pipe), 0) << out;
  EXPECT_EQ(ReadText(a / "results.csv"), ReadText(m / "results.csv"));
  EXPECT_EQ(ReadText(a / "summary.json"), ReadText(m / "summary.json"));

  // The autotuner on the same machinery: its candidates' runs over 2 ranks give the
  // search, the log and the tuned file of 2 threads.
  const fs::path tune = Scratch("tune.yaml");
  std::ofstream(tune) << "scenario: {duration: 3, reference: [[0, 0], [1, 0.5]]}\n"
                         "tuning: {budget: 60, seeds: [1, 2, 3]}\n";
  const fs::path ta = Scratch("tuned_threads.yaml"), tm = Scratch("tuned_mpi.yaml");
  for (const fs::path& p : {ta, tm}) {
    fs::remove(p);
    fs::remove(p.string() + ".evaluations.csv");
  }
  const std::string targs =
      "autotune --controller lqg_lqg --quiet --config " + tune.string();
  ASSERT_EQ(ampc::testing::RunAmpcExe(targs + " --threads 2 --out " + ta.string(), &out),
            0)
      << out;
  const std::string tmpi = "mpirun --allow-run-as-root --oversubscribe -n 2 " +
                           std::string(AMPC_EXE) + " " + targs + " --out " + tm.string() +
                           " > /dev/null 2>&1";
  ASSERT_EQ(std::system(tmpi.c_str()), 0);
  EXPECT_EQ(ReadText(ta), ReadText(tm));
  EXPECT_EQ(ReadText(ta.string() + ".evaluations.csv"),
            ReadText(tm.string() + ".evaluations.csv"));
}

}  // namespace
