#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "ampc/common/input_error.h"
#include "ampc/identification/log_data.h"
#include "ampc/identification/lpv_identification.h"
#include "ampc/identification/lpv_yaml_internal.h"
#include "ampc/studies/commands_internal.h"
#include "ampc/studies/output_file.h"

namespace ampc::cli {
namespace {

struct IdentifyOptions {
  std::string log;
  std::vector<double> rho_grid;
  std::vector<std::string> inputs = {"u"};
  std::vector<std::string> outputs = {"theta_cog"};
  std::string schedule = "payload";
  double m3 = 0.2;
  int order = 2;
  std::string predictor = "innovation";
  int max_iterations = 200;
  int min_segment = 50;
  std::string out;
};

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

int RunIdentify(const IdentifyOptions& o) {
  CheckOutputFile(o.out);
  LogColumns columns;
  columns.inputs = o.inputs;
  columns.outputs = o.outputs;
  columns.schedule = o.schedule;
  columns.rho_offset = o.schedule == "rho" ? 0.0 : o.m3;
  try {
    columns.Validate();
  } catch (const std::invalid_argument& e) {
    throw InputError("", "columns", e.what());
  }
  const LogData log = ReadLogCsv(o.log, columns);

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
  const LpvIdentificationResult result = IdentifyLpvModel(log, settings);
  WriteFileAtomically(o.out, [&](std::ostream& os) {
    internal::WriteIdentifiedLpvYaml(os, result, log);
  });
  PrintReport(std::cout, result, log);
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
  sub->add_option(
         "--rho-grid", opts->rho_grid,
         "Grid of rho = m3 + payload, kg (default: the values in the log; others "
         "are interpolated)")
      ->delimiter(',');
  sub->add_option("--input", opts->inputs, "Input column(s)")
      ->capture_default_str()
      ->delimiter(',');
  sub->add_option("--output", opts->outputs, "Output column(s)")
      ->capture_default_str()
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
