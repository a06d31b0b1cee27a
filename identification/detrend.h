#pragma once

/// @file
/// Operating points of a log: a plant logged around an equilibrium (tank levels in cm,
/// pump voltages in V) has columns far from zero, while the black-box ARMAX models of
/// IdentifyLpvModel have no constant term. Removing each column's mean over every
/// segment of constant ρ turns the log into deviations from the segment's operating
/// point (the analogue of MATLAB's detrend(data, 0)), which the local models describe.

#include <vector>

#include <Eigen/Dense>

#include "ampc/identification/log_data.h"

namespace ampc {

/// The means removed from one segment of constant ρ.
struct SegmentMeans {
  int begin = 0;           ///< First sample index.
  int end = 0;             ///< One past the last sample index.
  double rho = 0.0;        ///< Scheduling value of the segment.
  Eigen::VectorXd u_mean;  ///< nu input means.
  Eigen::VectorXd y_mean;  ///< ny output means.
};

/// Subtracts from every input and output column its mean over each segment of
/// constant ρ (SplitBySchedule with `tolerance`); returns the means, one per segment.
/// @throws std::invalid_argument when tolerance < 0 or the log is empty.
std::vector<SegmentMeans> RemoveSegmentMeans(LogData* log, double tolerance);

/// The operating point at ρ: the sample-weighted mean over the segments within
/// `tolerance` of `rho` of their means (`u` selects inputs, else outputs); empty when
/// no segment is at ρ.
Eigen::VectorXd OperatingPointAt(const std::vector<SegmentMeans>& means, double rho,
                                 double tolerance, bool inputs);

}  // namespace ampc
