#include "ampc/identification/log_data.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <istream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "ampc/common/csv.h"
#include "ampc/common/input_error.h"
#include "ampc/common/input_file.h"
#include "ampc/common/number_text.h"

namespace ampc {

void LogColumns::Validate() const {
  std::vector<std::string> all = {time};
  if (schedule != kNoSchedule) all.push_back(schedule);
  if (inputs.empty()) throw std::invalid_argument("LogColumns: inputs is empty");
  if (outputs.empty()) throw std::invalid_argument("LogColumns: outputs is empty");
  all.insert(all.end(), inputs.begin(), inputs.end());
  all.insert(all.end(), outputs.begin(), outputs.end());
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (all[i].empty()) throw std::invalid_argument("LogColumns: a column name is empty");
    for (std::size_t j = 0; j < i; ++j) {
      if (all[i] == all[j]) {
        throw std::invalid_argument("LogColumns: column '" + all[i] + "' is named twice");
      }
    }
  }
  if (!std::isfinite(rho_offset)) {
    throw std::invalid_argument("LogColumns: rho_offset must be finite");
  }
  if (!(sample_time_tolerance > 0.0 && sample_time_tolerance < 1.0)) {
    throw std::invalid_argument(
        "LogColumns: sample_time_tolerance must be in (0, 1), got " +
        SignificantText(sample_time_tolerance, 10));
  }
}

LogData ReadLogCsv(const std::string& path, const LogColumns& columns) {
  std::istringstream in(ReadInputFile(path));
  return ParseLogCsv(in, path, columns);
}

LogData ParseLogCsv(std::istream& in, const std::string& name,
                    const LogColumns& columns) {
  columns.Validate();
  CsvReader csv(in, name);
  std::vector<std::string> header;
  if (!csv.Next(&header)) throw InputError(name, "header", "the file is empty");
  std::map<std::string, int> index;
  for (int i = 0; i < static_cast<int>(header.size()); ++i) {
    if (header[i].empty()) continue;
    if (!index.emplace(header[i], i).second) {
      throw InputError(name, header[i], "column appears twice in the header");
    }
  }
  // Wanted columns in the order t, inputs, outputs, schedule.
  std::vector<std::string> wanted = {columns.time};
  wanted.insert(wanted.end(), columns.inputs.begin(), columns.inputs.end());
  wanted.insert(wanted.end(), columns.outputs.begin(), columns.outputs.end());
  const bool scheduled = columns.schedule != kNoSchedule;
  if (scheduled) wanted.push_back(columns.schedule);
  std::vector<int> col;
  for (const std::string& w : wanted) {
    const auto it = index.find(w);
    if (it == index.end()) throw InputError(name, w, "column missing from the header");
    col.push_back(it->second);
  }

  std::vector<std::vector<double>> values(wanted.size());
  int row = 0;
  std::vector<std::string> cells;
  while (csv.Next(&cells)) {
    ++row;
    const std::string where =
        "row " + std::to_string(row) + " (line " + std::to_string(csv.line()) + ")";
    if (cells.size() != header.size()) {
      throw InputError(name, "row " + std::to_string(row),
                       "has " + std::to_string(cells.size()) + " cells, the header has " +
                           std::to_string(header.size()) + " (line " +
                           std::to_string(csv.line()) + ")");
    }
    for (std::size_t c = 0; c < wanted.size(); ++c) {
      values[c].push_back(CsvNumber(cells[col[c]], name, wanted[c], where));
    }
  }
  const int n = row;
  if (n < 3) {
    throw InputError(name, "", "needs at least 3 data rows, has " + std::to_string(n));
  }

  LogData log;
  log.file = name;
  log.input_names = columns.inputs;
  log.output_names = columns.outputs;
  log.schedule_name = columns.schedule;
  const int nu = static_cast<int>(columns.inputs.size());
  const int ny = static_cast<int>(columns.outputs.size());
  log.t = Eigen::Map<const Eigen::VectorXd>(values[0].data(), n);
  log.u.resize(n, nu);
  log.y.resize(n, ny);
  for (int j = 0; j < nu; ++j) {
    log.u.col(j) = Eigen::Map<const Eigen::VectorXd>(values[1 + j].data(), n);
  }
  for (int j = 0; j < ny; ++j) {
    log.y.col(j) = Eigen::Map<const Eigen::VectorXd>(values[1 + nu + j].data(), n);
  }
  log.rho = scheduled
                ? Eigen::VectorXd(
                      Eigen::Map<const Eigen::VectorXd>(values.back().data(), n).array() +
                      columns.rho_offset)
                : Eigen::VectorXd::Constant(n, columns.rho_offset);

  for (int k = 1; k < n; ++k) {
    if (!(log.t(k) > log.t(k - 1))) {
      throw InputError(name, columns.time,
                       "not strictly increasing at row " + std::to_string(k + 1) + " (" +
                           SignificantText(log.t(k), 10) + " after " +
                           SignificantText(log.t(k - 1), 10) + ")");
    }
  }
  // The nominal step is the median step (robust to the one step that is wrong); the
  // sample time is the mean step, within the tolerance of it when all steps are.
  std::vector<double> steps(n - 1);
  for (int k = 1; k < n; ++k) steps[k - 1] = log.t(k) - log.t(k - 1);
  std::nth_element(steps.begin(), steps.begin() + (n - 1) / 2, steps.end());
  const double nominal = steps[(n - 1) / 2];
  log.ts = (log.t(n - 1) - log.t(0)) / (n - 1);
  for (int k = 1; k < n; ++k) {
    const double dt = log.t(k) - log.t(k - 1);
    if (std::abs(dt - nominal) > columns.sample_time_tolerance * nominal) {
      throw InputError(name, columns.time,
                       "non-uniform sampling at row " + std::to_string(k + 1) +
                           ": step " + SignificantText(dt, 10) + " s against the usual " +
                           SignificantText(nominal, 10) + " s (tolerance " +
                           SignificantText(columns.sample_time_tolerance * 100, 10) +
                           " %)");
    }
  }
  return log;
}

}  // namespace ampc
