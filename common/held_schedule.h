#pragma once

/// @file
/// common/: what every module shares: the error for bad user input (input_error.h) and
/// the one piecewise-constant schedule type (this file), used for payloads, references
/// and any other signal held between breakpoints.

#include <algorithm>
#include <cmath>
#include <iterator>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace ampc {

/// A piecewise-constant signal: value_i holds from t_i until t_{i+1}; the first point's
/// value also holds before t_0.
struct HeldSchedule {
  std::vector<std::pair<double, double>>
      points;  ///< (t s, value), t strictly increasing.

  /// A schedule that holds `value` for ever.
  static HeldSchedule Constant(double value) { return HeldSchedule{{{0.0, value}}}; }

  /// The value at time t.
  double At(double t) const {
    if (points.empty()) return 0.0;
    // The last point with t_i ≤ t (binary search: excitation schedules are long).
    const auto after = std::upper_bound(
        points.begin(), points.end(), t,
        [](double time, const std::pair<double, double>& p) { return time < p.first; });
    return after == points.begin() ? points.front().second : std::prev(after)->second;
  }

  /// @throws std::invalid_argument naming `what` when empty, not finite or not
  ///         strictly increasing in t.
  void Validate(const std::string& what) const {
    if (points.empty()) throw std::invalid_argument(what + ": the schedule is empty");
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (!std::isfinite(points[i].first) || !std::isfinite(points[i].second)) {
        throw std::invalid_argument(what + ": point " + std::to_string(i) +
                                    " is not finite");
      }
      if (i > 0 && !(points[i].first > points[i - 1].first)) {
        throw std::invalid_argument(what + ": times must increase (point " +
                                    std::to_string(i) + ")");
      }
    }
  }

  bool operator==(const HeldSchedule&) const = default;  ///< Same points.
};

}  // namespace ampc
