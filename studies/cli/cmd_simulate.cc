// `ampc simulate`: one open-loop run of a plant fidelity, written as the trace CSV.

#include <cmath>
#include <cstdint>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "ampc/common/csv.h"
#include "ampc/common/input_error.h"
#include "ampc/common/input_file.h"
#include "ampc/common/limits.h"
#include "ampc/common/number_text.h"
#include "ampc/models/plant_parameters.h"
#include "ampc/models/plant_simulator.h"
#include "ampc/studies/cli/commands_internal.h"
#include "ampc/studies/engine/output_file.h"
#include "ampc/studies/engine/study_engine.h"
#include "ampc/studies/engine/study_output.h"
#include "ampc/studies/engine/trace_csv.h"
#include "ampc/studies/experiments/excitation.h"
#include "ampc/studies/experiments/excitation_experiment.h"

namespace ampc::cli {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

struct SimulateOptions {
  std::string plant;
  std::string controller = "none";
  double torque = 0.0;
  std::string torque_file;
  double duration = 10.0;
  std::optional<double> payload;  // kg; closed loop: replaces the scenario's schedule
  std::string initial;
  std::string integrator = "rk4";
  double dt = 1e-3;
  double ts = 0.01;
  double rtol = 1e-9;
  std::string params_file;
  std::string out;
  std::string config;
  bool quiet = false;
  // Excitation of a closed-loop identification experiment.
  std::string excitation = "none";
  std::string excite = "torque";
  double amplitude = 2.0;
  double reference_amplitude = 0.1;
  std::vector<double> band = {0.05, 5.0};
  std::uint64_t seed = 1;
  std::vector<double> payload_steps;
  QpDumpOptions dump;  // --dump-qps
};

// The excitation settings of the command line for the torque (amplitude) or the
// reference (reference_amplitude, seed + 1).
ExcitationSettings ExcitationOf(const SimulateOptions& o, bool reference) {
  ExcitationSettings e;
  try {
    e.kind = ParseExcitationKind(o.excitation);
  } catch (const std::invalid_argument& err) {
    throw InputError("", "--excitation", err.what());
  }
  e.amplitude = reference ? o.reference_amplitude : o.amplitude;
  if (o.band.size() != 2) throw InputError("", "--band", "expects F_LOW,F_HIGH in Hz");
  e.f_low = o.band[0];
  e.f_high = o.band[1];
  e.seed = reference ? o.seed + 1 : o.seed;
  try {
    e.Validate(o.ts);
  } catch (const std::invalid_argument& err) {
    const std::string what = err.what();
    const std::string field = what.rfind("amplitude", 0) == 0
                                  ? (reference ? "--reference-amplitude" : "--amplitude")
                                  : "--band";
    throw InputError("", field, what.substr(what.find(": ") + 2));
  }
  return e;
}

// A (t, u) table held between its rows: u(t) = u_i of the last t_i ≤ t (0 before).
struct TorqueTable {
  std::vector<double> t;
  std::vector<double> u;
  double At(double time) const {
    double value = 0.0;
    for (size_t i = 0; i < t.size() && t[i] <= time + 1e-12; ++i) value = u[i];
    return value;
  }
};

TorqueTable ReadTorqueTable(const std::string& path) {
  std::istringstream in(ReadInputFile(path));
  CsvReader csv(in, path);
  std::vector<std::string> header;
  if (!csv.Next(&header)) throw InputError(path, "", "is empty (expected a t,u header)");
  int ct = -1, cu = -1;
  for (size_t i = 0; i < header.size(); ++i) {
    if (header[i] == "t") ct = static_cast<int>(i);
    if (header[i] == "u") cu = static_cast<int>(i);
  }
  if (ct < 0 || cu < 0) throw InputError(path, "header", "must name the columns t and u");
  TorqueTable table;
  std::vector<std::string> cells;
  while (csv.Next(&cells)) {
    if (cells.size() != header.size()) {
      throw InputError(path, csv.where(),
                       "has " + std::to_string(cells.size()) + " values, the header " +
                           std::to_string(header.size()));
    }
    std::vector<double> values;
    for (size_t i = 0; i < cells.size(); ++i)
      values.push_back(csv.Number(cells[i], header[i]));
    if (!table.t.empty() && !(values[ct] > table.t.back())) {
      throw InputError(path, csv.where(), "t must be strictly increasing");
    }
    table.t.push_back(values[ct]);
    table.u.push_back(values[cu]);
  }
  if (table.t.empty()) throw InputError(path, "", "has no rows");
  return table;
}

// The checks of the timing options, shared by both kinds of run.
void CheckTiming(const SimulateOptions& o) {
  if (o.payload && !(std::isfinite(*o.payload) && *o.payload >= 0.0)) {
    throw InputError("", "--payload", "must be >= 0 kg");
  }
  if (!(std::isfinite(o.ts) && o.ts > 0.0)) throw InputError("", "--ts", "must be > 0");
  if (!(std::isfinite(o.dt) && o.dt > 0.0 && o.dt <= o.ts * (1 + 1e-12))) {
    throw InputError("", "--dt", "must be in (0, ts = " + std::to_string(o.ts) + "]");
  }
  if (!(std::isfinite(o.rtol) && o.rtol > 0.0))
    throw InputError("", "--rtol", "must be > 0");
  const double samples = o.duration / o.ts;
  if (samples > kMaxScenarioSamples) {  // before lround, which would overflow
    throw InputError("", "--duration",
                     "is " + RoundTripText(samples) + " samples of --ts: at most " +
                         RoundTripText(kMaxScenarioSamples) + " (the samples limit)");
  }
  const long n = std::lround(samples);
  if (!(std::isfinite(o.duration) && o.duration > 0.0) || n < 1 ||
      std::abs(samples - static_cast<double>(n)) > 1e-6) {
    throw InputError(
        "", "--duration",
        "must be a positive multiple of the sample time " + std::to_string(o.ts) + " s");
  }
}

// The plant of --params (else `fallback`) with --initial applied: the initial angles,
// one per link, and the arm held where it starts (its set points). Returns the initial
// angles in degrees (θ₀ = −10°, the arm at its set points, without --initial).
std::vector<double> InitialPosture(const SimulateOptions& o, PlantParameters* params) {
  std::vector<double> deg(static_cast<std::size_t>(params->num_links()));
  deg[0] = -10.0;
  for (std::size_t i = 1; i < deg.size(); ++i)
    deg[i] = params->arm_setpoint[i - 1] / kDeg;
  if (o.initial.empty()) return deg;
  deg = SplitNumbers(o.initial, "--initial");
  if (static_cast<int>(deg.size()) != params->num_links()) {
    throw InputError("", "--initial",
                     "expects " + std::to_string(params->num_links()) +
                         " comma-separated angles in degrees, got " +
                         std::to_string(deg.size()));
  }
  for (std::size_t i = 1; i < deg.size(); ++i)
    params->arm_setpoint[i - 1] = deg[i] * kDeg;
  return deg;
}

PlantIntegration Integration(const SimulateOptions& o) {
  PlantIntegration i;
  i.integrator = ParseIntegratorKind(o.integrator);
  i.dt = o.dt;
  i.rtol = o.rtol;
  return i;
}

void Report(const SimulateOptions& o, bool fell, double fell_at, std::size_t rows) {
  if (fell) {
    std::ostringstream s;
    s << "simulate: the robot fell (|theta_cog| > 60 deg) at t = " << fell_at
      << " s; trace ends there";
    Note(o.quiet, s.str());
  }
  Note(o.quiet, "simulate: wrote " + std::to_string(rows) + " rows to " + o.out);
}

// Closed loop: the controller `o.controller` as the study configuration (the paper
// defaults, or --config) sets it, run by the study engine on that configuration's
// scenario (reference, payload schedule, noise) with the duration, plant fidelity,
// payload, initial posture, integrator and plant parameters of the command line.
int RunClosedLoopSimulate(const SimulateOptions& o) {
  CheckOutputFile(o.out, {o.config, o.params_file, o.torque_file});
  CheckInputsOutsideFolder(o.dump.dir, {o.config, o.params_file, o.out});
  StudyConfig config = o.config.empty() ? StudyConfig{} : LoadStudyConfig(o.config);
  const ControllerSettings controller = config.Settings([&] {
    const auto row = GetController(o.controller, "--controller");
    RequireCascadeController(*row, "", "--controller");
    return row->name;
  }());
  if (o.plant == "pendulum") {
    throw InputError("", "--plant",
                     "closed loop runs on the full or rigid plant (the pendulum is the "
                     "design model)");
  }
  CheckTiming(o);
  CheckQpDump(o.dump, {controller.name()});
  std::optional<FolderLock> dump_lock;  // no other run writes the folder meanwhile
  if (!o.dump.dir.empty()) dump_lock.emplace(o.dump.dir);
  PlantParameters params =
      o.params_file.empty() ? config.plant : LoadPlantParameters(o.params_file);
  Scenario& s = config.scenario;
  s.plant = o.plant;
  s.duration = o.duration;
  s.ts = o.ts;
  if (o.payload) s.payload = HeldSchedule::Constant(*o.payload);
  if (!o.payload_steps.empty()) {
    try {
      s.payload = PayloadSteps(o.payload_steps, o.duration);
    } catch (const std::invalid_argument& e) {
      throw InputError("", "--payload-steps", e.what());
    }
  }
  if (!o.initial.empty() || !o.params_file.empty())
    s.initial_deg = InitialPosture(o, &params);
  const bool excited = o.excitation != "none";
  const bool on_torque = excited && (o.excite == "torque" || o.excite == "both");
  const bool on_reference = excited && (o.excite == "reference" || o.excite == "both");
  ExcitationExperiment excitation;
  if (on_reference) excitation.reference = ExcitationOf(o, true);
  try {
    s.Validate();
  } catch (const std::invalid_argument& e) {
    throw InputError("", "--duration/--ts/--payload", e.what());
  }
  if (on_torque) excitation.torque = ExcitationOf(o, false);
  PlantIntegration integration = Integration(o);
  integration.compute = config.integration.compute;  // computation charged: --config's
  const ClosedLoopResult run = RunExcitationExperiment(controller, s, params, excitation,
                                                       integration, o.dump.Capture());
  const Trace trace = ClosedLoopTrace(run);
  WriteFileAtomically(o.out, [&trace](std::ostream& out) { WriteTraceCsv(out, trace); });
  Report(o, run.metrics.fell, run.metrics.fell_at.value_or(0.0), trace.rows.size());
  if (!o.dump.dir.empty()) {
    const int files = WriteQpDump(o.dump, {{controller.name(), &run.qps}});
    Note(o.quiet, "simulate: wrote " + std::to_string(files) + " QP files to " +
                      o.dump.dir + (files == 0 ? " (the controller solves no QP)" : ""));
  }
  return 0;
}

int RunSimulate(const SimulateOptions& o) {
  if (o.controller != "none") return RunClosedLoopSimulate(o);
  if (!o.dump.dir.empty()) {
    throw InputError("", "--dump-qps", "needs a closed loop with an MPC (--controller)");
  }
  CheckOutputFile(o.out, {o.config, o.params_file, o.torque_file});
  if (o.excitation != "none") {
    throw InputError("", "--excitation",
                     "needs a closed loop (--controller NAME): the plant is unstable, "
                     "identification data come from a stabilised loop");
  }
  if (!o.payload_steps.empty()) {
    throw InputError("", "--payload-steps", "is for closed-loop runs (--controller)");
  }
  PlantParameters params = LoadParamsOption(o.params_file);
  CheckTiming(o);
  const long n = std::lround(o.duration / o.ts);
  const std::vector<double> deg = InitialPosture(o, &params);
  JointState initial;
  initial.q = Eigen::VectorXd::Zero(params.num_coordinates());
  initial.qd = Eigen::VectorXd::Zero(params.num_coordinates());
  for (int i = 0; i < params.num_links(); ++i) {
    initial.q(1 + i) = deg[static_cast<std::size_t>(i)] * kDeg;
  }
  TorqueTable table;
  if (!o.torque_file.empty()) {
    table = ReadTorqueTable(o.torque_file);
  } else {
    if (!std::isfinite(o.torque)) throw InputError("", "--torque", "must be finite");
    table.t = {0.0};
    table.u = {o.torque};
  }
  const PlantIntegration integration = Integration(o);
  SimulatorSettings settings;
  settings.plant = ParsePlantFidelity(o.plant);
  settings.integrator = integration.integrator;
  settings.ts = o.ts;
  settings.dt = integration.dt;
  settings.dopri.rel_tol = integration.rtol;
  settings.dopri.abs_tol = integration.rtol * 1e-3;
  PlantSimulator sim(params, settings, initial,
                     HeldSchedule::Constant(o.payload.value_or(0.0)));

  Trace trace;
  trace.num_links = params.num_links();
  trace.rows.reserve(static_cast<size_t>(n) + 1);
  for (long k = 0;; ++k) {
    const PlantSample s = sim.Sample();
    const double u = sim.Saturate(table.At(s.t));
    trace.rows.push_back(
        TraceRow{s.t, s.joints.q, s.joints.qd, s.theta_cog, s.payload, u, {}});
    if (k == n || sim.fallen()) break;
    sim.Step(u);
  }
  WriteFileAtomically(o.out, [&trace](std::ostream& out) { WriteTraceCsv(out, trace); });
  Report(o, sim.fallen(), sim.fell_at(), trace.rows.size());
  return 0;
}

}  // namespace

void RegisterSimulateCommand(CLI::App& app, Action* action) {
  const auto [sub, o] =
      AddCommand(app, action, "simulate",
                 "One run of a plant fidelity, written as the trace CSV "
                 "(open loop with --controller none)",
                 &RunSimulate);
  AddPlantOption(sub, &o->plant);
  std::string names;
  for (const std::string& n : RegisteredControllers()) names += n + ", ";
  sub->add_option(
         "--controller", o->controller,
         "Controller closing the loop at Ts (" + names +
             "configured as in --config; reference, payload schedule and noise "
             "of its scenario), or none (open loop under --torque/--torque-file)")
      ->capture_default_str();
  auto* torque =
      sub->add_option("--torque", o->torque,
                      "Constant wheel torque tau_w, N*m (saturated at the limit)")
          ->capture_default_str();
  auto* torque_file = sub->add_option(
      "--torque-file", o->torque_file,
      "CSV with columns t,u: the wheel torque held from each t on (0 before)");
  torque->excludes(torque_file);
  sub->add_option("--duration", o->duration, "Simulated time, s (a multiple of --ts)")
      ->capture_default_str();
  sub->add_option("--payload", o->payload,
                  "Payload at the gripper, kg, constant (open loop: default 0; closed "
                  "loop: replaces the scenario's schedule)");
  auto* steps = sub->add_option("--payload-steps", o->payload_steps,
                                "Closed loop: the payload stepped through these values "
                                "(kg), each held for an equal part of the duration")
                    ->delimiter(',');
  steps->excludes("--payload");
  sub->add_option("--excitation", o->excitation,
                  "Closed loop: identification excitation added to the torque and/or "
                  "the position reference: none, prbs or multisine")
      ->capture_default_str()
      ->check(CLI::IsMember({"none", "prbs", "multisine"}));
  sub->add_option("--excite", o->excite,
                  "Where the excitation enters: torque, "
                  "reference or both")
      ->capture_default_str()
      ->check(CLI::IsMember({"torque", "reference", "both"}));
  sub->add_option("--amplitude", o->amplitude, "Excitation peak on the torque, N*m")
      ->capture_default_str();
  sub->add_option("--reference-amplitude", o->reference_amplitude,
                  "Excitation peak on the position reference, m")
      ->capture_default_str();
  sub->add_option("--band", o->band, "Excitation band F_LOW,F_HIGH, Hz")
      ->capture_default_str()
      ->delimiter(',');
  sub->add_option("--seed", o->seed,
                  "Seed of the excitation (the reference's is seed + 1); the sensor "
                  "noise's is the scenario's")
      ->capture_default_str();
  AddConfigOption(sub, &o->config,
                  "Study configuration (YAML) for the closed loop's controller, scenario "
                  "and plant");
  sub->add_option("--initial", o->initial,
                  "Initial joint angles theta0,theta1,theta2,theta3 in degrees (default: "
                  "theta0 = -10, the arm at its set points); the arm is held at the "
                  "initial angles (servo set points / locked posture)");
  sub->add_option("--integrator", o->integrator,
                  "Plant integrator: rk4 (fixed step --dt) or "
                  "rk45 (adaptive Dormand-Prince, steps <= --dt)")
      ->capture_default_str()
      ->check(CLI::IsMember({"rk4", "rk45"}));
  sub->add_option("--dt", o->dt, "RK4 step (rk45: largest step), s")
      ->capture_default_str();
  AddTsOption(sub, &o->ts, "Control sample time (ZOH period, one trace row each), s");
  sub->add_option("--rtol", o->rtol, "Relative tolerance of rk45 (absolute: rtol/1000)")
      ->capture_default_str();
  AddParamsOption(sub, &o->params_file);
  AddQpDumpOptions(sub, &o->dump);
  AddOutOption(sub, &o->out, "Trace CSV to write");
  AddQuietFlag(sub, &o->quiet);
}

}  // namespace ampc::cli
