#pragma once

/// @file
/// The trace CSV of docs/file-formats.md ("Trace CSV") (`ampc simulate`, `ampc study`): a
/// header row, then one row per control sample, SI units, angles in radians. The columns
/// start with t, x, theta0, theta1, theta2, theta3, x_dot, theta0_dot, theta1_dot,
/// theta2_dot, theta3_dot, theta_cog, payload, u (theta_i for each link of the chain),
/// followed by any extra columns a closed-loop run adds (x_ref, theta_ref, x_meas,
/// theta_meas, …).

#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace ampc {

/// One row of a trace.
struct TraceRow {
  double t = 0.0;             ///< Time, s.
  Eigen::VectorXd q;          ///< (x, θ₀, …, θ_{n−1}), m and rad.
  Eigen::VectorXd qd;         ///< Rates of q.
  double theta_cog = 0.0;     ///< θ_cog, rad.
  double payload = 0.0;       ///< m_p in effect, kg.
  double u = 0.0;             ///< Applied (saturated) wheel torque τ_w, N·m.
  std::vector<double> extra;  ///< Values of the extra columns, in their order.
};

/// A trace: rows of the same chain length with the same extra columns.
struct Trace {
  int num_links = 4;                       ///< n: theta0…theta{n−1} columns.
  std::vector<std::string> extra_columns;  ///< Names of columns after `u`.
  std::vector<TraceRow> rows;              ///< One per control sample.

  /// The header: the columns docs/file-formats.md names, then the extra ones.
  std::vector<std::string> Columns() const;
};

/// Writes the CSV (header and rows; numbers with 17 significant digits where needed to
/// read back exactly).
/// @throws std::invalid_argument when a row's sizes disagree with num_links or
///         extra_columns (naming the row).
void WriteTraceCsv(std::ostream& out, const Trace& trace);

}  // namespace ampc
