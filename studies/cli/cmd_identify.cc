#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "ampc/common/csv.h"
#include "ampc/common/input_error.h"
#include "ampc/common/input_file.h"
#include "ampc/common/number_text.h"
#include "ampc/core/systems/lpv_file.h"
#include "ampc/identification/identify_log.h"
#include "ampc/identification/tank_greybox.h"
#include "ampc/models/plant_parameters.h"
#include "ampc/models/plants/plant.h"
#include "ampc/studies/cli/commands_internal.h"
#include "ampc/studies/engine/interrupt.h"
#include "ampc/studies/engine/output_file.h"

namespace ampc::cli {
namespace {

struct IdentifyOptions {
  std::string log;
  std::string model = "blackbox";
  std::vector<double> rho_grid;
  std::vector<std::string> inputs = {"u"};
  std::vector<std::string> outputs;  // blackbox: theta_cog; greybox: x, theta_cog
  std::string schedule = "payload";
  double m3 = 0.2;
  int order = 2;
  std::string predictor = "innovation";
  int max_iterations = 200;
  int min_segment = 50;
  double validation_fraction = 0.3;
  int k_steps = 20;
  int burn_in = 100;
  int order_scan = 0;
  std::string order_scan_csv;
  bool no_friction = false;
  std::string params_file;
  std::string validation_csv;
  std::string out;
  std::string plant;     // --plant: the row whose names are the defaults
  std::string fidelity;  // --fidelity: the row's fidelity (its parameter defaults)
  std::string detrend;   // none | mean; empty: mean with a --plant other than the robot
  const CLI::App* app = nullptr;  // to tell the options given from their defaults
};

// " UNIT" for a scheduling value in the report ("" when it has none).
std::string UnitText(const std::string& unit) { return unit.empty() ? "" : " " + unit; }

void PrintValidation(std::ostream& os, const std::vector<PointValidation>& vals,
                     const LpvFile& file, int k_steps, const std::string& unit) {
  if (vals.empty()) {
    os << "Validation: no held-out data (segments too short, or "
          "--validation-fraction 0)\n";
    return;
  }
  char line[256];
  os << "Validation on held-out data (one-step and " << k_steps
     << "-step prediction fit, NRMSE %; residual whiteness over 25 lags):\n";
  for (const PointValidation& v : vals) {
    for (int o = 0; o < file.ny(); ++o) {
      const OutputValidationSummary& s = v.outputs[static_cast<std::size_t>(o)];
      std::snprintf(line, sizeof line,
                    "  rho = %.6g%s  %-12s one-step %7.3f %%  %d-step %7.3f %%  max |r| "
                    "%.3f (bound %.3f, %d lags outside): %s\n",
                    v.rho, UnitText(unit).c_str(),
                    file.outputs[static_cast<std::size_t>(o)].c_str(), s.one_step_fit,
                    k_steps, s.k_step_fit, s.max_autocorrelation, s.bound, s.lags_outside,
                    s.white ? "white" : "NOT white");
      os << line;
    }
  }
}

void PrintReport(std::ostream& os, const LpvIdentificationResult& r, const LogData& log) {
  char line[256];
  os << "Identified LPV model from " << log.file << ": " << log.samples()
     << " samples, Ts = " << log.ts << " s, order " << r.fit_settings.order
     << " per output, predictor " << to_string(r.fit_settings.form) << "\n";
  const std::string unit = UnitText(log.schedule_unit);
  os << "Segments of constant rho:\n";
  for (const ScheduleSegment& s : r.segments) {
    std::snprintf(line, sizeof line, "  t = [%.6g, %.6g] s  rho = %.6g%s  %d samples%s\n",
                  log.t(s.begin), log.t(s.end - 1), s.rho, unit.c_str(), s.samples(),
                  s.used ? "" : "  (too short, not fitted)");
    os << line;
  }
  os << "Grid points:\n";
  for (const IdentifiedPoint& p : r.points) {
    std::snprintf(line, sizeof line, "  rho = %.6g%s: %s, continuous model %s\n", p.rho,
                  unit.c_str(), p.fit ? "identified" : "interpolated",
                  p.continuous.ok ? "available" : "not available");
    os << line;
    if (!p.continuous.ok) os << "    (" << p.continuous.reason << ")\n";
    if (!p.fit) continue;
    for (std::size_t o = 0; o < p.fit->outputs.size(); ++o) {
      const OutputFit& f = p.fit->outputs[o];
      std::snprintf(line, sizeof line,
                    "    %-12s fit %7.3f %%  residual RMS %.4g  %d iterations  %s%s\n",
                    log.output_names[o].c_str(), f.fit_percent, f.residual_rms,
                    f.iterations, f.termination.c_str(),
                    f.covariance_available ? "" : "  (no standard deviations)");
      os << line;
    }
  }
}

void PrintGreyBoxReport(std::ostream& os, const GreyBoxLpvResult& r, const LogData& log) {
  char line[256];
  os << "Grey-box LPV model (virtual pendulum) from " << log.file << ": " << log.samples()
     << " samples, Ts = " << log.ts << " s\n";
  for (const GreyBoxPoint& p : r.points) {
    std::snprintf(
        line, sizeof line,
        "  rho = %.6g kg: %d segment(s), %d samples fitted, %d iterations, %s\n", p.rho,
        p.segments, p.fit.samples, p.fit.iterations, p.fit.termination.c_str());
    os << line;
    for (const EstimatedQuantity& q : p.fit.quantities) {
      std::snprintf(line, sizeof line,
                    "    %-18s %12.6g %-7s +- %.3g (95 %%: [%.6g, %.6g])\n",
                    q.name.c_str(), q.value, q.unit.c_str(), 1.96 * q.std, q.low, q.high);
      os << line;
    }
    for (int o = 0; o < 2; ++o) {
      std::snprintf(line, sizeof line,
                    "    %-12s one-step fit %7.3f %%  residual RMS %.4g\n",
                    log.output_names[static_cast<std::size_t>(o)].c_str(),
                    p.fit.fit_percent(o), p.fit.residual_rms(o));
      os << line;
    }
  }
  os << "  (M_e and m_cog enter only as M_t = M_e + m_cog; the identifiable combinations "
        "are the equivalent length J/(m l) and the coupling m l/M_t)\n";
}

void PrintOrderScan(std::ostream& os, const std::vector<OrderScanRow>& rows,
                    int k_steps) {
  char line[256];
  os << "Order selection (blackbox, held-out data; mean over identified points and "
        "outputs):\n  order  params  fit one-step %  held-out one-step %  "
        "held-out "
     << k_steps << "-step %  whiteness (lags outside)\n";
  for (const OrderScanRow& r : rows) {
    std::snprintf(line, sizeof line, "  %5d  %6d  %14.3f  %19.3f  %16.3f  %d\n", r.order,
                  r.parameters, r.fit, r.one_step, r.k_step, r.lags_outside);
    os << line;
  }
}

}  // namespace

std::string IdentifyReport(const LogIdentification& result, int k_steps) {
  std::ostringstream report;
  if (result.greybox) {
    PrintGreyBoxReport(report, *result.greybox, result.split.fit);
  } else {
    PrintReport(report, *result.blackbox, result.split.fit);
  }
  PrintValidation(report, result.validation, result.file, k_steps,
                  result.split.fit.schedule_unit);
  if (result.identified_points == 1) {
    report << "The scheduling value never changes in the log: this is a one-point model "
              "(a controller uses it at every rho, unscheduled).\n";
  }
  if (!result.order_scan.empty()) PrintOrderScan(report, result.order_scan, k_steps);
  return report.str();
}

namespace {

// `--model greybox --plant quadruple_tank`: the outlets and valve splits.
int RunTankGreyBox(const IdentifyOptions& o, const LogData& log, const Plant& plant) {
  if (log.u.cols() != 2 || log.y.cols() != 2) {
    throw InputError("", "--input/--output",
                     "the quadruple tank's grey box needs two inputs (v1, v2) and two "
                     "outputs (h1, h2)");
  }
  if (o.detrend == "mean") {
    throw InputError("", "--detrend",
                     "the quadruple tank's grey box fits absolute levels");
  }
  if (log.rho.maxCoeff() - log.rho.minCoeff() > 1e-6) {
    throw InputError(log.file, log.schedule_name,
                     "changes in the log: the quadruple tank's grey box fits one valve "
                     "setting (one log per setting)");
  }
  const TankGreyBoxFit fit =
      FitQuadrupleTankGreyBox(log, plant, plant.DefaultParameters(), o.max_iterations);
  if (!fit.covariance_available) {
    throw InputError(log.file, "excitation",
                     "an excitation too weak to identify the quadruple tank's outlets "
                     "and valve splits (rank-deficient Jacobian); step both pumps");
  }
  WriteFileAtomically(o.out, [&](std::ostream& os) { WriteLpvFile(os, fit.file); });
  char line[256];
  std::cout
      << "Grey-box model (quadruple tank: outlets and valve splits, output error on "
         "the nonlinear equations) from "
      << log.file << ": " << log.samples() << " samples, Ts = " << log.ts << " s, "
      << fit.iterations << " iterations, " << fit.termination << "\n";
  for (const EstimatedQuantity& q : fit.quantities) {
    std::snprintf(line, sizeof line, "  %-8s %12.6g %-5s +- %.3g (95 %%: [%.6g, %.6g])\n",
                  q.name.c_str(), q.value, q.unit.c_str(), 1.96 * q.std, q.low, q.high);
    std::cout << line;
  }
  for (int j = 0; j < 2; ++j) {
    std::snprintf(line, sizeof line,
                  "  %-8s simulation fit %7.3f %%  residual RMS %.4g\n",
                  log.output_names[static_cast<std::size_t>(j)].c_str(),
                  fit.fit_percent(j), fit.residual_rms(j));
    std::cout << line;
  }
  std::cout << "  (the model file: the linearization at the equilibrium of the mean "
               "voltages; no held-out validation)\n";
  std::cout << "Wrote " << o.out << "\n";
  return 0;
}

int RunIdentify(const IdentifyOptions& o) {
  // Every output a regular file (or new), none the same file as an input or another.
  CheckInputFile(o.log);
  if (!o.params_file.empty()) CheckInputFile(o.params_file);
  CheckOutputFile(o.out, {o.log, o.params_file, o.order_scan_csv, o.validation_csv});
  if (!o.order_scan_csv.empty()) {
    if (o.model != "blackbox" || o.order_scan < 1) {
      throw InputError("", "--order-scan-csv",
                       "needs --model blackbox and --order-scan N");
    }
    CheckOutputFile(o.order_scan_csv, {o.log, o.params_file, o.validation_csv});
  }
  if (!o.validation_csv.empty()) {
    CheckOutputFile(o.validation_csv, {o.log, o.params_file});
  }
  const bool grey = o.model == "greybox";
  const auto given = [&o](const char* name) {
    return o.app != nullptr && o.app->get_option(name)->count() > 0;
  };
  // The physical options, before the log is read: a mass is finite and not negative.
  if (!(std::isfinite(o.m3) && o.m3 >= 0.0)) {
    throw InputError("", "--m3",
                     "is " + NumberText(o.m3) + ": a mass (kg) must be finite and >= 0");
  }
  LogColumns columns;
  std::string unit = "kg";
  bool detrend = o.detrend == "mean";
  // The robot's columns (a trace of `ampc simulate`) unless --plant names another row
  // (the robot's fidelities, as `simulate --plant` takes them, name the robot too).
  const bool robot = o.plant.empty() || o.plant == "robot" || o.plant == "full" ||
                     o.plant == "rigid" || o.plant == "pendulum";
  std::shared_ptr<const Plant> plant;
  if (robot) {
    columns.inputs = o.inputs;
    columns.outputs = !o.outputs.empty() ? o.outputs
                      : grey             ? std::vector<std::string>{"x", "theta_cog"}
                                         : std::vector<std::string>{"theta_cog"};
    columns.schedule = o.schedule;
    // m₃ turns a payload column into ρ; a column that is not a payload is ρ itself.
    const bool payload = o.schedule == "payload" || given("--m3");
    columns.rho_offset = payload ? o.m3 : 0.0;
    if (!payload && o.schedule != "rho") unit = "";
  } else {
    plant = GetPlant(o.plant, o.fidelity, "--plant");
    if (grey && plant->name() != "quadruple_tank") {
      throw InputError("", "--model",
                       "greybox: the plant '" + o.plant +
                           "' declares no grey-box structure (the robot's virtual "
                           "pendulum and the quadruple tank's outlets and valves have "
                           "one); use --model blackbox");
    }
    const auto names = [](const std::vector<SignalSpec>& signals) {
      std::vector<std::string> out;
      for (const SignalSpec& s : signals) out.push_back(s.name);
      return out;
    };
    columns.inputs = given("--input") ? o.inputs : names(plant->inputs());
    columns.outputs = given("--output") ? o.outputs : names(plant->outputs());
    columns.schedule = kNoSchedule;
    for (const PlantParameterSpec& spec : plant->parameters()) {
      if (spec.steps) {
        columns.schedule = spec.name;
        break;
      }
    }
    if (given("--schedule")) columns.schedule = o.schedule;
    const int index = plant->ParameterIndex(columns.schedule);
    unit = index >= 0 ? plant->parameters()[static_cast<std::size_t>(index)].unit : "";
    columns.rho_offset = given("--m3") ? o.m3 : 0.0;
    detrend = !grey && o.detrend != "none";  // the tank's grey box fits absolute levels
  }
  try {
    columns.Validate();
  } catch (const std::invalid_argument& e) {
    throw InputError("", "columns", e.what());
  }
  LogData log = ReadLogCsv(o.log, columns);
  log.schedule_unit = unit;
  // The robot's rho is a mass (the last link's and the payload): positive.
  if (robot && unit == "kg") {
    for (double r : o.rho_grid) {
      if (!(r > 0.0)) {
        throw InputError("", "--rho-grid",
                         "holds " + NumberText(r) + ": rho is a mass (kg), > 0");
      }
    }
    if (log.rho.size() > 0 && !(log.rho.minCoeff() > 0.0)) {
      throw InputError(log.file, log.schedule_name,
                       "gives rho = " + NumberText(log.rho.minCoeff()) +
                           " kg: rho (the last link's mass + payload) must be > 0");
    }
  }
  if (grey && plant) return RunTankGreyBox(o, log, *plant);
  if (grey && (columns.inputs.size() != 1 || columns.outputs.size() != 2)) {
    throw InputError("", "--input/--output",
                     "the grey-box model needs one input (the wheel torque) and two "
                     "outputs (position, lean angle)");
  }

  IdentifyLogOptions options;
  LpvIdentificationSettings& settings = options.settings;
  settings.fit.order = o.order;
  settings.fit.max_iterations = o.max_iterations;
  settings.fit.form = o.predictor == "innovation" ? PredictorForm::kInnovation
                      : o.predictor == "arx"      ? PredictorForm::kArx
                                                  : PredictorForm::kOutputError;
  settings.rho_grid = o.rho_grid;
  settings.min_segment_samples = o.min_segment;
  try {
    settings.Validate();
  } catch (const std::invalid_argument& e) {
    throw InputError("", "options", e.what());
  }
  if (!(o.validation_fraction >= 0.0 && o.validation_fraction <= 0.9)) {
    throw InputError("", "--validation-fraction", "must be in [0, 0.9]");
  }
  options.model = grey ? IdentifiedModelKind::kGreyBox : IdentifiedModelKind::kBlackBox;
  options.validation_fraction = o.validation_fraction;
  options.k_steps = o.k_steps;
  options.burn_in = o.burn_in;
  options.order_scan = grey ? 0 : o.order_scan;
  options.detrend = detrend;
  options.checkpoint = [] { ThrowIfInterrupted(); };
  if (grey) {
    const PlantParameters params = LoadParamsOption(o.params_file);
    options.greybox.initial.wheel_radius = params.wheel_radius;
    options.greybox.initial.gravity = params.gravity;
    options.greybox.fit_friction = !o.no_friction;
    options.greybox.max_iterations = o.max_iterations;
  }
  LogIdentification result = IdentifyLog(log, options);
  if (plant && columns.schedule != kNoSchedule) result.file.parameter = columns.schedule;

  WriteFileAtomically(o.out, [&](std::ostream& os) { WriteLpvFile(os, result.file); });
  if (!o.validation_csv.empty()) {
    WriteFileAtomically(o.validation_csv,
                        [&](std::ostream& os) { WriteValidationCsv(os, result); });
  }
  if (!o.order_scan_csv.empty()) {
    WriteFileAtomically(o.order_scan_csv, [&](std::ostream& os) {
      WriteOrderScanCsv(os, result.order_scan, o.k_steps);
    });
  }
  std::cout << IdentifyReport(result, o.k_steps);
  std::cout << "Wrote " << o.out << "\n";
  return 0;
}

}  // namespace

void RegisterIdentifyCommand(CLI::App& app, Action* action) {
  const auto [sub, opts] = AddCommand(
      app, action, "identify",
      "Fit local linear models to a logged experiment and assemble the LPV model",
      &RunIdentify);
  sub->add_option("--log", opts->log, "Log CSV (a trace from `ampc simulate` is valid)")
      ->required();
  sub->add_option("--model", opts->model,
                  "blackbox (ARMAX per output, Ceres) or greybox (the virtual pendulum's "
                  "physical parameters, continuous time; outputs position and lean; "
                  "with --plant quadruple_tank: its outlets and valve splits)")
      ->capture_default_str()
      ->check(CLI::IsMember({"blackbox", "greybox"}));
  sub->add_option("--validation-fraction", opts->validation_fraction,
                  "Last part of every segment held out for validation (0: none)")
      ->capture_default_str();
  sub->add_option("--k-step", opts->k_steps, "Horizon of the k-step validation, samples")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  sub->add_option("--burn-in", opts->burn_in,
                  "Held-out samples not scored at the start of each held-out segment "
                  "(the predictor forgets its unknown initial state; a few of the "
                  "slowest time constants)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100000));
  sub->add_option("--order-scan", opts->order_scan,
                  "blackbox: also fit orders 1..N and print their held-out fit and "
                  "residual whiteness (order selection)")
      ->check(CLI::Range(0, 10));
  sub->add_option("--order-scan-csv", opts->order_scan_csv,
                  "blackbox: also write the order scan (fit, residual RMS, held-out fit "
                  "and whiteness per order) as CSV, for scripts/plot_order_scan.py");
  sub->add_flag("--no-friction", opts->no_friction,
                "greybox: hold the wheel friction b_x at 0 instead of estimating it");
  sub->add_option("--validation-csv", opts->validation_csv,
                  "Also write the held-out predictions (rho, output, k, y, one-step, "
                  "k-step) for a figure");
  AddParamsOption(sub, &opts->params_file);
  sub->add_option(
         "--rho-grid", opts->rho_grid,
         "Grid of rho = mass of the last link + payload, kg (default: the values in "
         "the log; others "
         "are interpolated)")
      ->delimiter(',');
  opts->app = sub;
  sub->add_option("--plant", opts->plant,
                  "A row of the plant table (`ampc plants`): its input and output names "
                  "and its first stepping parameter are the default columns (none: one "
                  "grid point), the means removed (--detrend mean); blackbox only, "
                  "except for the robot (robot, full, rigid, pendulum: its trace "
                  "columns, as without --plant)");
  sub->add_option("--fidelity", opts->fidelity,
                  "With --plant: the row's fidelity, whose parameter defaults are the "
                  "grey box's known values and initial guess (default: the row's first)");
  sub->add_option("--detrend", opts->detrend,
                  "none or mean: remove every input's and output's mean over each "
                  "segment of constant rho (a log around an operating point; default: "
                  "mean with a --plant other than the robot, none otherwise)")
      ->check(CLI::IsMember({"none", "mean"}));
  sub->add_option("--input,--inputs", opts->inputs, "Input column(s)")
      ->capture_default_str()
      ->delimiter(',');
  sub->add_option("--output,--outputs", opts->outputs,
                  "Output column(s) (default: theta_cog; greybox: x,theta_cog; with "
                  "--plant: the row's outputs)")
      ->delimiter(',');
  sub->add_option(
         "--schedule", opts->schedule,
         "Scheduling column: a payload (rho = mass of the last link + payload), "
         "'rho', any other column (rho itself), or 'none' (rho constant: one grid "
         "point); with --plant: its first stepping parameter")
      ->capture_default_str();
  sub->add_option("--m3", opts->m3,
                  "Mass of the last link added to the scheduling column, kg (default: "
                  "to a column named payload only)")
      ->capture_default_str();
  sub->add_option("--order", opts->order, "Model order per output")
      ->capture_default_str()
      ->check(CLI::Range(1, 20));
  sub->add_option("--predictor", opts->predictor,
                  "Cost: innovation (one-step prediction error, estimated Kalman gain), "
                  "arx (equation error) or output_error (simulation error; stable plants "
                  "only)")
      ->capture_default_str()
      ->check(CLI::IsMember({"innovation", "arx", "output_error"}));
  sub->add_option("--max-iterations", opts->max_iterations, "Ceres iteration limit")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_option("--min-segment", opts->min_segment,
                  "Shortest segment of constant rho that is fitted, samples")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  AddOutOption(sub, &opts->out, "LPV model file to write (YAML)");
}

}  // namespace ampc::cli
