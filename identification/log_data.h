#pragma once

/// @file
/// Experiment logs for identification: a CSV with a header row, the time column, input
/// and output columns and a scheduling column. A trace CSV from `ampc simulate` is a
/// valid log with the default column names.

#include <iosfwd>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace ampc {

/// LogColumns::schedule for a log without a scheduling column (ρ constant).
inline constexpr const char* kNoSchedule = "none";

/// Which columns of a log to read, and how to turn the scheduling column into ρ.
struct LogColumns {
  std::string time = "t";                   ///< Time column, s.
  std::vector<std::string> inputs = {"u"};  ///< Input columns (≥ 1), e.g. τ_w N·m.
  std::vector<std::string> outputs = {"theta_cog"};  ///< Output columns (≥ 1).
  /// Scheduling column; "none" (kNoSchedule): no column, ρ ≡ rho_offset (one grid
  /// point, an LTI model).
  std::string schedule = "payload";
  /// Added to the scheduling column to give ρ: m₃ = 0.2 kg for a `payload` column
  /// (ρ = m₃ + m_p, docs/plant.md), 0 for a column that already holds ρ. Finite.
  double rho_offset = 0.2;
  /// Largest allowed |Δt_k − Δt_med| / Δt_med, with Δt_med the median sample interval;
  /// in (0, 1).
  double sample_time_tolerance = 1e-3;

  /// Checks the names are non-empty and distinct and the numbers in range.
  /// @throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// A log read into memory: N samples of nu inputs, ny outputs and ρ.
struct LogData {
  std::string file;                       ///< Where it came from (for messages).
  double ts = 0.0;                        ///< Mean sample interval, s (> 0).
  Eigen::VectorXd t;                      ///< N sample times, s, strictly increasing.
  Eigen::MatrixXd u;                      ///< N × nu inputs.
  Eigen::MatrixXd y;                      ///< N × ny outputs.
  Eigen::VectorXd rho;                    ///< N scheduling values ρ (offset applied).
  std::vector<std::string> input_names;   ///< nu column names.
  std::vector<std::string> output_names;  ///< ny column names.
  std::string schedule_name;              ///< Scheduling column name.
  std::string schedule_unit = "kg";       ///< Unit of ρ in messages ("" for none).

  int samples() const { return static_cast<int>(t.size()); }  ///< N.
};

/// Reads a log CSV file (see LogColumns); other columns are ignored, so they may hold
/// text. Needs at least 3 rows.
/// @throws InputError(path, column or "header", problem) when the file cannot be read, a
///         column is missing or repeated, a row has the wrong number of cells, a cell
///         is not a finite number (naming its row), t is not strictly increasing, or the
///         sampling is not uniform within the tolerance.
/// @throws std::invalid_argument when `columns` is invalid.
LogData ReadLogCsv(const std::string& path, const LogColumns& columns = {});

/// The same as ReadLogCsv on a stream; `name` is used as the file in errors.
LogData ParseLogCsv(std::istream& in, const std::string& name,
                    const LogColumns& columns = {});

}  // namespace ampc
