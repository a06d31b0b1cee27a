#include "ampc/identification/identify_log.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>

#include "ampc/common/csv.h"
#include "ampc/common/input_error.h"
#include "ampc/common/number_text.h"

namespace ampc {
namespace {

// Sample-weighted mean of a figure over the runs.
double Weighted(const std::vector<ValidationResult>& runs, int o,
                double OutputValidation::*field) {
  double sum = 0.0, n = 0.0;
  for (const ValidationResult& r : runs) {
    sum += r.samples * (r.outputs[static_cast<std::size_t>(o)].*field);
    n += r.samples;
  }
  return n > 0.0 ? sum / n : 0.0;
}

OutputValidationSummary Summarize(const std::vector<ValidationResult>& runs, int o) {
  OutputValidationSummary s;
  s.one_step_fit = Weighted(runs, o, &OutputValidation::one_step_fit);
  s.k_step_fit = Weighted(runs, o, &OutputValidation::k_step_fit);
  s.max_autocorrelation = Weighted(runs, o, &OutputValidation::max_autocorrelation);
  s.residual_rms = Weighted(runs, o, &OutputValidation::residual_rms);
  for (const ValidationResult& r : runs) {
    const OutputValidation& v = r.outputs[static_cast<std::size_t>(o)];
    s.white = s.white && v.white;
    s.lags_outside += v.lags_outside;
    s.bound = v.bound;
  }
  return s;
}

// A grey-box point whose identifiable combinations are not identifiable, or more than
// 20 % uncertain, is an excitation too weak: an input error naming the log.
void CheckGreyBoxExcitation(const GreyBoxLpvResult& result, const std::string& file) {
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
      throw InputError(file, "excitation", msg);
    }
    if (weak) {
      char msg[300];
      std::snprintf(msg, sizeof msg,
                    "an excitation too weak to identify at rho = %.6g kg: equivalent "
                    "length %.4g +- %.2g m, coupling %.4g +- %.2g m (more than 20 %% "
                    "uncertain; excite the loop, e.g. ampc simulate --excitation prbs)",
                    p.rho, L.value, L.std, c.value, c.std);
      throw InputError(file, "excitation", msg);
    }
  }
}

}  // namespace

void CheckExcitation(const LogData& log, double tolerance, int min_segment) {
  std::vector<ScheduleSegment> segments = SplitBySchedule(log.rho, tolerance);
  GroupBySchedule(&segments, tolerance, min_segment);
  for (const ScheduleSegment& s : segments) {
    if (!s.used) continue;
    char where[160];
    std::snprintf(where, sizeof where, "t = [%.6g, %.6g] s (rho = %.6g%s%s)",
                  log.t(s.begin), log.t(s.end - 1), s.rho,
                  log.schedule_unit.empty() ? "" : " ", log.schedule_unit.c_str());
    // A column the fit's squared errors cannot hold (|value| near 1e154 and above): the
    // cost overflows before any iteration.
    const auto check_size = [&](const Eigen::VectorXd& v, const std::string& name) {
      if (!std::isfinite(v.squaredNorm())) {
        throw InputError(log.file, name,
                         std::string("values too large on ") + where + " (up to " +
                             SignificantText(v.cwiseAbs().maxCoeff(), 6) +
                             "): their squares overflow; rescale the column");
      }
    };
    for (int j = 0; j < log.u.cols(); ++j) {
      const Eigen::VectorXd u = log.u.col(j).segment(s.begin, s.samples());
      const std::string& name = log.input_names[static_cast<std::size_t>(j)];
      check_size(u, name);
      const double spread = u.maxCoeff() - u.minCoeff();
      if (!(spread > 1e-9 * std::max(1.0, u.cwiseAbs().maxCoeff()))) {
        throw InputError(log.file, name,
                         std::string("is constant on ") + where +
                             ": an excitation too weak to identify");
      }
    }
    // A constant output answers nothing (its fit would be 0 % or a meaningless 100 %).
    for (int j = 0; j < log.y.cols(); ++j) {
      const Eigen::VectorXd y = log.y.col(j).segment(s.begin, s.samples());
      const std::string& name = log.output_names[static_cast<std::size_t>(j)];
      check_size(y, name);
      const double spread = y.maxCoeff() - y.minCoeff();
      if (!(spread > 1e-12 * std::max(1.0, y.cwiseAbs().maxCoeff()))) {
        throw InputError(log.file, name,
                         std::string("is constant on ") + where +
                             ": the output does not respond, nothing to identify");
      }
    }
  }
}

namespace {

// A model or figure that overflowed (data too large or too ill-scaled for the fit's
// arithmetic) is refused, never written.
void CheckFiniteFit(const LpvFile& file, const std::string& log_file) {
  for (const LpvFilePoint& p : file.points) {
    std::string bad;
    const auto matrix = [&](const Eigen::MatrixXd& m, const char* name) {
      if (bad.empty() && !m.allFinite()) bad = name;
    };
    for (const std::optional<StateSpace>* ss : {&p.discrete, &p.continuous}) {
      if (!*ss) continue;
      matrix((*ss)->A, "A");
      matrix((*ss)->B, "B");
      matrix((*ss)->C, "C");
      matrix((*ss)->D, "D");
    }
    matrix(p.innovation_gain, "K");
    for (const auto& [name, value] : p.fit) {
      if (bad.empty() && std::isnan(value)) bad = name;
    }
    if (!bad.empty()) {
      throw InputError(log_file, "",
                       "the fit at " + file.parameter + " = " +
                           SignificantText(p.rho, 6) + " is not finite (" + bad +
                           "): the data overflow its arithmetic; rescale the columns");
    }
  }
}

}  // namespace

std::vector<PointValidation> ValidateLpvFile(LpvFile* file, const LogSplit& split,
                                             double tolerance, int k_steps, int burn_in) {
  ValidationSettings vs;
  vs.k_steps = k_steps;
  vs.burn_in = burn_in;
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
      const OutputValidationSummary s = Summarize(v.runs, o);
      p.fit[name + ".validation.one_step_fit"] = s.one_step_fit;
      p.fit[name + ".validation.k_step_fit"] = s.k_step_fit;
      p.fit[name + ".validation.max_autocorrelation"] = s.max_autocorrelation;
      p.fit[name + ".validation.white"] = s.white ? 1.0 : 0.0;
      v.outputs.push_back(s);
    }
    out.push_back(std::move(v));
  }
  return out;
}

std::vector<OrderScanRow> ScanOrders(const LogSplit& split,
                                     const LpvIdentificationSettings& base, int max_order,
                                     int k_steps, int burn_in,
                                     const std::function<void()>& checkpoint) {
  std::vector<OrderScanRow> rows;
  for (int n = 1; n <= max_order; ++n) {
    if (checkpoint) checkpoint();
    LpvIdentificationSettings s = base;
    s.fit.order = n;
    s.rho_grid.clear();
    s.min_segment_samples = std::max(s.min_segment_samples, 2 * n + 1);
    const LpvIdentificationResult r = IdentifyLpvModel(split.fit, s);
    LpvFile f = IdentifiedLpvFile(r, split.fit);
    const std::vector<PointValidation> vals =
        ValidateLpvFile(&f, split, s.rho_tolerance, k_steps, burn_in);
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
      for (const OutputValidationSummary& o : v.outputs) {
        row.one_step += o.one_step_fit;
        row.k_step += o.k_step_fit;
        row.held_out_residual += o.residual_rms;
        row.lags_outside += o.lags_outside;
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

LogIdentification IdentifyLog(const LogData& log, const IdentifyLogOptions& options) {
  const IdentifyLogOptions& o = options;
  const LpvIdentificationSettings& settings = o.settings;
  settings.Validate();
  if (!(o.validation_fraction >= 0.0 && o.validation_fraction <= 0.9)) {
    throw std::invalid_argument("validation_fraction must be in [0, 0.9]");
  }
  if (o.k_steps < 1 || o.burn_in < 0 || o.order_scan < 0) {
    throw std::invalid_argument("k_steps must be >= 1, burn_in and order_scan >= 0");
  }
  const bool grey = o.model == IdentifiedModelKind::kGreyBox;
  if (grey && (log.u.cols() != 1 || log.y.cols() != 2)) {
    throw std::invalid_argument(
        "the grey-box model needs one input (the wheel torque) and two outputs "
        "(position, lean angle)");
  }
  LogIdentification r;
  LogData detrended;
  if (o.detrend) {
    detrended = log;
    r.means = RemoveSegmentMeans(&detrended, settings.rho_tolerance);
  }
  const LogData& data = o.detrend ? detrended : log;
  CheckExcitation(data, settings.rho_tolerance, settings.min_segment_samples);
  r.rho_tolerance = settings.rho_tolerance;
  r.split = HoldOut(data, o.validation_fraction, settings.rho_tolerance,
                    settings.min_segment_samples, o.burn_in + o.k_steps + 10);
  const LogSplit& split = r.split;
  if (grey) {
    r.greybox = IdentifyGreyBoxLpv(split.fit, o.greybox, settings.rho_tolerance,
                                   settings.min_segment_samples);
    CheckGreyBoxExcitation(*r.greybox, log.file);
    r.file = GreyBoxLpvFile(*r.greybox, split.fit);
  } else {
    r.blackbox = IdentifyLpvModel(split.fit, settings);
    r.file = IdentifiedLpvFile(*r.blackbox, split.fit);
  }
  r.file.source += " (" + std::to_string(split.fit.samples()) + " samples fitted, " +
                   std::to_string(log.samples() - split.fit.samples()) + " held out)";
  r.validation =
      ValidateLpvFile(&r.file, split, settings.rho_tolerance, o.k_steps, o.burn_in);
  CheckFiniteFit(r.file, log.file);
  if (o.detrend) {
    r.file.source += ", each column's mean over each segment of constant " +
                     r.file.parameter + " removed";
    for (LpvFilePoint& p : r.file.points) {
      if (p.innovation_gain.size() == 0) continue;  // interpolated
      const Eigen::VectorXd u = OperatingPointAt(r.means, p.rho, r.rho_tolerance, true);
      const Eigen::VectorXd y = OperatingPointAt(r.means, p.rho, r.rho_tolerance, false);
      for (Eigen::Index j = 0; j < u.size(); ++j) {
        p.fit["operating_point." + log.input_names[static_cast<std::size_t>(j)]] = u(j);
      }
      for (Eigen::Index j = 0; j < y.size(); ++j) {
        p.fit["operating_point." + log.output_names[static_cast<std::size_t>(j)]] = y(j);
      }
    }
  }
  for (const LpvFilePoint& p : r.file.points) {
    r.identified_points += p.innovation_gain.size() > 0;
  }
  if (!grey && o.order_scan > 0) {
    r.order_scan =
        ScanOrders(split, settings, o.order_scan, o.k_steps, o.burn_in, o.checkpoint);
  }
  return r;
}

void WriteValidationCsv(std::ostream& os, const LogIdentification& result) {
  const LpvFile& file = result.file;
  const double tolerance = result.rho_tolerance;
  os << CsvLine({"rho", "output", "k", "y", "one_step", "k_step"}) << "\n";
  for (const PointValidation& v : result.validation) {
    std::size_t run = 0;
    for (const HeldOutSegment& h : result.split.held_out) {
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
}

void WriteOrderScanCsv(std::ostream& os, const std::vector<OrderScanRow>& rows,
                       int k_steps) {
  os << CsvLine({"order", "parameters", "fit_percent", "residual_rms",
                 "held_out_one_step_fit", "held_out_k_step_fit", "held_out_residual_rms",
                 "lags_outside", "k_steps"})
     << "\n";
  for (const OrderScanRow& r : rows) {
    os << CsvLine({std::to_string(r.order), std::to_string(r.parameters),
                   SignificantText(r.fit, 10), SignificantText(r.residual, 10),
                   SignificantText(r.one_step, 10), SignificantText(r.k_step, 10),
                   SignificantText(r.held_out_residual, 10),
                   std::to_string(r.lags_outside), std::to_string(k_steps)})
       << "\n";
  }
}

}  // namespace ampc
