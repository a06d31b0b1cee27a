#include "ampc/core/loops/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ampc {

namespace {

void CheckTs(double ts, const char* who) {
  if (!(ts > 0.0)) throw std::invalid_argument(std::string(who) + ": ts must be > 0");
}

void CheckRange(std::size_t size, std::size_t begin, std::size_t end, const char* who) {
  if (begin >= size || end > size || end <= begin) {
    throw std::invalid_argument(std::string(who) + ": sample range [" +
                                std::to_string(begin) + ", " + std::to_string(end) +
                                ") is outside a signal of " + std::to_string(size) +
                                " samples");
  }
}

// Index of the first sample from which |e - target| stays within band until end.
std::optional<std::size_t> EnterBand(const std::vector<double>& y, std::size_t begin,
                                     std::size_t end, double target, double band) {
  std::size_t i = end;
  while (i > begin && std::abs(y[i - 1] - target) <= band) --i;
  if (i == end) return std::nullopt;  // the last sample is outside the band
  return i;
}

}  // namespace

ErrorMetrics ComputeErrorMetrics(const std::vector<double>& error, double ts) {
  CheckTs(ts, "ComputeErrorMetrics");
  ErrorMetrics m;
  if (error.empty()) return m;
  double abs_sum = 0.0;
  double sq_sum = 0.0;
  for (double e : error) {
    abs_sum += std::abs(e);
    sq_sum += e * e;
  }
  m.iae = abs_sum * ts;
  m.ise = sq_sum * ts;
  m.mae = abs_sum / static_cast<double>(error.size());
  return m;
}

double ComputeIsci(const std::vector<double>& u, double ts) {
  CheckTs(ts, "ComputeIsci");
  double sum = 0.0;
  for (double v : u) sum += v * v;
  return sum * ts;
}

std::optional<double> SettlingTime(const std::vector<double>& y, double ts,
                                   std::size_t step_index, std::size_t end_index,
                                   double before, double after, double band) {
  CheckTs(ts, "SettlingTime");
  CheckRange(y.size(), step_index, end_index, "SettlingTime");
  const double size = std::abs(after - before);
  if (size == 0.0) return std::nullopt;
  const auto enter = EnterBand(y, step_index, end_index, after, band * size);
  if (!enter) return std::nullopt;
  return static_cast<double>(*enter - step_index) * ts;
}

std::optional<double> RecoveryTime(const std::vector<double>& e, double ts,
                                   std::size_t event_index, std::size_t end_index,
                                   double tolerance) {
  CheckTs(ts, "RecoveryTime");
  CheckRange(e.size(), event_index, end_index, "RecoveryTime");
  const auto enter = EnterBand(e, event_index, end_index, 0.0, tolerance);
  if (!enter) return std::nullopt;
  return static_cast<double>(*enter - event_index) * ts;
}

double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  q = std::clamp(q, 0.0, 1.0);
  std::sort(values.begin(), values.end());
  const double pos = q * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  const double frac = pos - static_cast<double>(lo);
  return values[lo] + frac * (values[hi] - values[lo]);
}

}  // namespace ampc
