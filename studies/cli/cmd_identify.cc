#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "ampc/common/csv.h"
#include "ampc/common/input_error.h"
#include "ampc/common/number_text.h"
#include "ampc/core/systems/lpv_file.h"
#include "ampc/identification/greybox_model.h"
#include "ampc/identification/log_data.h"
#include "ampc/identification/lpv_identification.h"
#include "ampc/identification/validation.h"
#include "ampc/models/plant_parameters.h"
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
  int order_scan = 0;
  std::string order_scan_csv;
  bool no_friction = false;
  std::string params_file;
  std::string validation_csv;
  std::string out;
};

constexpr int kBurnIn = 100;

// Validation of every identified point on the held-out data at its ρ: the figures go
// into the point's fit map ("NAME.validation.one_step_fit", …) and the report.
struct PointValidation {
  double rho = 0.0;
  std::vector<ValidationResult> runs;  // one per held-out segment
  std::vector<double> rho_of_run;
};

// Sample-weighted mean of a figure over the runs.
double Weighted(const PointValidation& v, int o, double OutputValidation::*field) {
  double sum = 0.0, n = 0.0;
  for (const ValidationResult& r : v.runs) {
    sum += r.samples * (r.outputs[static_cast<std::size_t>(o)].*field);
    n += r.samples;
  }
  return n > 0.0 ? sum / n : 0.0;
}

std::vector<PointValidation> Validate(LpvFile* file, const LogSplit& split,
                                      double tolerance, int k_steps) {
  ValidationSettings vs;
  vs.k_steps = k_steps;
  vs.burn_in = kBurnIn;
  std::vector<PointValidation> out;
  for (LpvFilePoint& p : file->points) {
    if (p.innovation_gain.size() == 0 || !p.discrete) continue;  // interpolated
    PointValidation v;
    v.rho = p.rho;
    for (const HeldOutSegment& h : split.held_out) {
      if (std::abs(h.rho - p.rho) > tolerance) continue;
      v.runs.push_back(ValidatePredictor(*p.discrete, p.innovation_gain, h.data, vs));
    }
    if (v.runs.empty()) continue;
    int samples = 0;
    for (const ValidationResult& r : v.runs) samples += r.samples;
    p.fit["validation.samples"] = samples;
    p.fit["validation.k_steps"] = k_steps;
    for (int o = 0; o < file->ny(); ++o) {
      const std::string name = file->outputs.at(static_cast<std::size_t>(o));
      p.fit[name + ".validation.one_step_fit"] =
          Weighted(v, o, &OutputValidation::one_step_fit);
      p.fit[name + ".validation.k_step_fit"] =
          Weighted(v, o, &OutputValidation::k_step_fit);
      p.fit[name + ".validation.max_autocorrelation"] =
          Weighted(v, o, &OutputValidation::max_autocorrelation);
      bool white = true;
      for (const ValidationResult& r : v.runs)
        white = white && r.outputs[static_cast<std::size_t>(o)].white;
      p.fit[name + ".validation.white"] = white ? 1.0 : 0.0;
    }
    out.push_back(std::move(v));
  }
  return out;
}

void PrintValidation(std::ostream& os, const std::vector<PointValidation>& vals,
                     const LpvFile& file, int k_steps) {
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
      bool white = true;
      int outside = 0;
      double bound = 0.0;
      for (const ValidationResult& r : v.runs) {
        white = white && r.outputs[static_cast<std::size_t>(o)].white;
        outside += r.outputs[static_cast<std::size_t>(o)].lags_outside;
        bound = r.outputs[static_cast<std::size_t>(o)].bound;
      }
      std::snprintf(line, sizeof line,
                    "  rho = %.6g kg  %-12s one-step %7.3f %%  %d-step %7.3f %%  max |r| "
                    "%.3f (bound %.3f, %d lags outside): %s\n",
                    v.rho, file.outputs[static_cast<std::size_t>(o)].c_str(),
                    Weighted(v, o, &OutputValidation::one_step_fit), k_steps,
                    Weighted(v, o, &OutputValidation::k_step_fit),
                    Weighted(v, o, &OutputValidation::max_autocorrelation), bound,
                    outside, white ? "white" : "NOT white");
      os << line;
    }
  }
}

// t index, rho, output, measured, one-step, k-step, residual: the figure's data.
void WriteValidationCsv(const std::string& path, const std::vector<PointValidation>& vals,
                        const LpvFile& file, const LogSplit& split, double tolerance) {
  WriteFileAtomically(path, [&](std::ostream& os) {
    os << CsvLine({"rho", "output", "k", "y", "one_step", "k_step"}) << "\n";
    for (const PointValidation& v : vals) {
      std::size_t run = 0;
      for (const HeldOutSegment& h : split.held_out) {
        if (std::abs(h.rho - v.rho) > tolerance || run >= v.runs.size()) continue;
        const ValidationResult& r = v.runs[run++];
        for (int o = 0; o < file.ny(); ++o) {
          for (Eigen::Index k = 0; k < h.data.y.rows(); ++k) {
            os << CsvLine({SignificantText(v.rho, 6),
                           file.outputs[static_cast<std::size_t>(o)], std::to_string(k),
                           SignificantText(h.data.y(k, o), 9),
                           SignificantText(r.one_step(k, o), 9),
                           SignificantText(r.k_step(k, o), 9)})
               << "\n";
          }
        }
      }
    }
  });
}

// Every used segment's inputs must move: a constant input identifies nothing.
void CheckExcitation(const LogData& log, double tolerance, int min_segment) {
  std::vector<ScheduleSegment> segments = SplitBySchedule(log.rho, tolerance);
  GroupBySchedule(&segments, tolerance, min_segment);
  for (const ScheduleSegment& s : segments) {
    if (!s.used) continue;
    for (int j = 0; j < log.u.cols(); ++j) {
      const Eigen::VectorXd u = log.u.col(j).segment(s.begin, s.samples());
      const double spread = u.maxCoeff() - u.minCoeff();
      if (!(spread > 1e-9 * std::max(1.0, u.cwiseAbs().maxCoeff()))) {
        char where[120];
        std::snprintf(where, sizeof where, "t = [%.6g, %.6g] s (rho = %.6g kg)",
                      log.t(s.begin), log.t(s.end - 1), s.rho);
        throw InputError(log.file, log.input_names[static_cast<std::size_t>(j)],
                         std::string("is constant on ") + where +
                             ": an excitation too weak to identify");
      }
    }
  }
}

void PrintReport(std::ostream& os, const LpvIdentificationResult& r, const LogData& log) {
  char line[256];
  os << "Identified LPV model from " << log.file << ": " << log.samples()
     << " samples, Ts = " << log.ts << " s, order " << r.fit_settings.order
     << " per output, predictor " << to_string(r.fit_settings.form) << "\n";
  os << "Segments of constant rho:\n";
  for (const ScheduleSegment& s : r.segments) {
    std::snprintf(line, sizeof line,
                  "  t = [%.6g, %.6g] s  rho = %.6g kg  %d samples%s\n", log.t(s.begin),
                  log.t(s.end - 1), s.rho, s.samples(),
                  s.used ? "" : "  (too short, not fitted)");
    os << line;
  }
  os << "Grid points:\n";
  for (const IdentifiedPoint& p : r.points) {
    std::snprintf(line, sizeof line, "  rho = %.6g kg: %s, continuous model %s\n", p.rho,
                  p.fit ? "identified" : "interpolated",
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

// One black-box order of the order scan: fit and held-out figures (means over the
// identified points and outputs, held-out ones weighted by samples).
struct OrderScanRow {
  int order = 0;
  int parameters = 0;              // per output
  double fit = 0.0;                // one-step fit % on the fitted data
  double residual = 0.0;           // RMS of the one-step residuals on the fitted data
  double one_step = 0.0;           // held-out one-step fit %
  double k_step = 0.0;             // held-out k-step fit %
  double held_out_residual = 0.0;  // held-out one-step residual RMS
  int lags_outside = 0;  // held-out residual autocorrelation lags outside the bound
};

// Black-box orders 1..n on the same split.
std::vector<OrderScanRow> ScanOrders(const LogSplit& split,
                                     const LpvIdentificationSettings& base, int max_order,
                                     int k_steps) {
  std::vector<OrderScanRow> rows;
  for (int n = 1; n <= max_order; ++n) {
    ThrowIfInterrupted();
    LpvIdentificationSettings s = base;
    s.fit.order = n;
    s.rho_grid.clear();
    s.min_segment_samples = std::max(s.min_segment_samples, 2 * n + 1);
    const LpvIdentificationResult r = IdentifyLpvModel(split.fit, s);
    LpvFile f = IdentifiedLpvFile(r, split.fit);
    const std::vector<PointValidation> vals =
        Validate(&f, split, s.rho_tolerance, k_steps);
    OrderScanRow row;
    row.order = n;
    int count = 0, vcount = 0;
    for (const IdentifiedPoint& p : r.points) {
      if (!p.fit) continue;
      row.parameters = p.fit->parameters;
      for (const OutputFit& of : p.fit->outputs) {
        row.fit += of.fit_percent;
        row.residual += of.residual_rms;
        ++count;
      }
    }
    for (const PointValidation& v : vals) {
      for (int o = 0; o < f.ny(); ++o) {
        row.one_step += Weighted(v, o, &OutputValidation::one_step_fit);
        row.k_step += Weighted(v, o, &OutputValidation::k_step_fit);
        row.held_out_residual += Weighted(v, o, &OutputValidation::residual_rms);
        for (const ValidationResult& run : v.runs)
          row.lags_outside += run.outputs[static_cast<std::size_t>(o)].lags_outside;
        ++vcount;
      }
    }
    if (count > 0) {
      row.fit /= count;
      row.residual /= count;
    }
    if (vcount > 0) {
      row.one_step /= vcount;
      row.k_step /= vcount;
      row.held_out_residual /= vcount;
    }
    rows.push_back(row);
  }
  return rows;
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

// The order scan as CSV (for scripts/plot_order_scan.py).
void WriteOrderScanCsv(const std::string& path, const std::vector<OrderScanRow>& rows,
                       int k_steps) {
  WriteFileAtomically(path, [&](std::ostream& os) {
    os << CsvLine({"order", "parameters", "fit_percent", "residual_rms",
                   "held_out_one_step_fit", "held_out_k_step_fit",
                   "held_out_residual_rms", "lags_outside", "k_steps"})
       << "\n";
    for (const OrderScanRow& r : rows) {
      os << CsvLine({std::to_string(r.order), std::to_string(r.parameters),
                     SignificantText(r.fit, 10), SignificantText(r.residual, 10),
                     SignificantText(r.one_step, 10), SignificantText(r.k_step, 10),
                     SignificantText(r.held_out_residual, 10),
                     std::to_string(r.lags_outside), std::to_string(k_steps)})
         << "\n";
    }
  });
}

int RunIdentify(const IdentifyOptions& o) {
  CheckOutputFile(o.out);
  if (!o.order_scan_csv.empty()) {
    if (o.model != "blackbox" || o.order_scan < 1) {
      throw InputError("", "--order-scan-csv",
                       "needs --model blackbox and --order-scan N");
    }
    CheckOutputFile(o.order_scan_csv);
  }
  const bool grey = o.model == "greybox";
  LogColumns columns;
  columns.inputs = o.inputs;
  columns.outputs = !o.outputs.empty() ? o.outputs
                    : grey             ? std::vector<std::string>{"x", "theta_cog"}
                                       : std::vector<std::string>{"theta_cog"};
  columns.schedule = o.schedule;
  columns.rho_offset = o.schedule == "rho" ? 0.0 : o.m3;
  try {
    columns.Validate();
  } catch (const std::invalid_argument& e) {
    throw InputError("", "columns", e.what());
  }
  const LogData log = ReadLogCsv(o.log, columns);
  if (grey && (columns.inputs.size() != 1 || columns.outputs.size() != 2)) {
    throw InputError("", "--input/--output",
                     "the grey-box model needs one input (the wheel torque) and two "
                     "outputs (position, lean angle)");
  }

  LpvIdentificationSettings settings;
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
  CheckExcitation(log, settings.rho_tolerance, settings.min_segment_samples);
  const LogSplit split = HoldOut(log, o.validation_fraction, settings.rho_tolerance,
                                 settings.min_segment_samples, kBurnIn + o.k_steps + 10);

  LpvFile file;
  std::ostringstream report;
  if (grey) {
    const PlantParameters params = LoadParamsOption(o.params_file);
    GreyBoxSettings g;
    g.initial.wheel_radius = params.wheel_radius;
    g.initial.gravity = params.gravity;
    g.fit_friction = !o.no_friction;
    g.max_iterations = o.max_iterations;
    const GreyBoxLpvResult result = IdentifyGreyBoxLpv(
        split.fit, g, settings.rho_tolerance, settings.min_segment_samples);
    for (const GreyBoxPoint& p : result.points) {
      const EstimatedQuantity& L = p.fit.Quantity("equivalent_length");
      const EstimatedQuantity& c = p.fit.Quantity("coupling");
      const bool weak = !p.fit.covariance_available || !(L.std < 0.2 * L.value) ||
                        !(c.std < 0.2 * std::abs(c.value));
      if (weak && !p.fit.covariance_available) {
        char msg[300];
        std::snprintf(msg, sizeof msg,
                      "an excitation too weak to identify at rho = %.6g kg: the "
                      "parameters are not identifiable from the log (rank-deficient "
                      "Jacobian); excite the loop, e.g. ampc simulate --excitation prbs",
                      p.rho);
        throw InputError(log.file, "excitation", msg);
      }
      if (weak) {
        char msg[300];
        std::snprintf(msg, sizeof msg,
                      "an excitation too weak to identify at rho = %.6g kg: equivalent "
                      "length %.4g +- %.2g m, coupling %.4g +- %.2g m (more than 20 %% "
                      "uncertain; excite the loop, e.g. ampc simulate --excitation prbs)",
                      p.rho, L.value, L.std, c.value, c.std);
        throw InputError(log.file, "excitation", msg);
      }
    }
    file = GreyBoxLpvFile(result, split.fit);
    PrintGreyBoxReport(report, result, split.fit);
  } else {
    const LpvIdentificationResult result = IdentifyLpvModel(split.fit, settings);
    file = IdentifiedLpvFile(result, split.fit);
    PrintReport(report, result, split.fit);
  }
  file.source += " (" + std::to_string(split.fit.samples()) + " samples fitted, " +
                 std::to_string(log.samples() - split.fit.samples()) + " held out)";
  const std::vector<PointValidation> vals =
      Validate(&file, split, settings.rho_tolerance, o.k_steps);
  PrintValidation(report, vals, file, o.k_steps);
  int identified = 0;
  for (const LpvFilePoint& p : file.points) identified += p.innovation_gain.size() > 0;
  if (identified == 1) {
    report << "The scheduling value never changes in the log: this is a one-point model "
              "(a controller uses it at every rho, unscheduled).\n";
  }
  std::vector<OrderScanRow> scan;
  if (!grey && o.order_scan > 0) {
    scan = ScanOrders(split, settings, o.order_scan, o.k_steps);
    PrintOrderScan(report, scan, o.k_steps);
  }
  WriteFileAtomically(o.out, [&](std::ostream& os) { WriteLpvFile(os, file); });
  if (!o.validation_csv.empty()) {
    WriteValidationCsv(o.validation_csv, vals, file, split, settings.rho_tolerance);
  }
  if (!o.order_scan_csv.empty()) WriteOrderScanCsv(o.order_scan_csv, scan, o.k_steps);
  std::cout << report.str();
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
                  "physical parameters, continuous time; outputs position and lean)")
      ->capture_default_str()
      ->check(CLI::IsMember({"blackbox", "greybox"}));
  sub->add_option("--validation-fraction", opts->validation_fraction,
                  "Last part of every segment held out for validation (0: none)")
      ->capture_default_str();
  sub->add_option("--k-step", opts->k_steps, "Horizon of the k-step validation, samples")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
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
         "Grid of rho = m3 + payload, kg (default: the values in the log; others "
         "are interpolated)")
      ->delimiter(',');
  sub->add_option("--input", opts->inputs, "Input column(s)")
      ->capture_default_str()
      ->delimiter(',');
  sub->add_option("--output", opts->outputs,
                  "Output column(s) (default: theta_cog; greybox: x,theta_cog)")
      ->delimiter(',');
  sub->add_option("--schedule", opts->schedule,
                  "Scheduling column: a payload (rho = m3 + payload) or 'rho'")
      ->capture_default_str();
  sub->add_option("--m3", opts->m3, "Mass of the last link added to a payload column, kg")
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
