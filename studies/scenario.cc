#include "ampc/studies/scenario.h"

#include <cmath>
#include <stdexcept>

namespace ampc {

double HeldSchedule::At(double t) const {
  double value = points.empty() ? 0.0 : points.front().second;
  for (const auto& [ti, vi] : points) {
    if (t >= ti)
      value = vi;
    else
      break;
  }
  return value;
}

void HeldSchedule::Validate(const std::string& what) const {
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

std::size_t Scenario::samples() const {
  return static_cast<std::size_t>(std::llround(duration / ts));
}

void Scenario::Validate() const {
  if (!(duration > 0.0) || !std::isfinite(duration)) {
    throw std::invalid_argument("scenario.duration must be > 0");
  }
  if (!(ts > 0.0) || !std::isfinite(ts))
    throw std::invalid_argument("scenario.ts must be > 0");
  if (std::abs(static_cast<double>(samples()) * ts - duration) > 1e-9 * duration) {
    throw std::invalid_argument("scenario.duration must be a whole number of samples ts");
  }
  if (plant != "full" && plant != "rigid") {
    throw std::invalid_argument("scenario.plant must be 'full' or 'rigid', not '" +
                                plant + "'");
  }
  for (double a : initial_deg) {
    if (!std::isfinite(a))
      throw std::invalid_argument("scenario.initial_deg is not finite");
  }
  reference.Validate("scenario.reference");
  payload.Validate("scenario.payload");
  for (const auto& [t, kg] : payload.points) {
    if (kg < 0.0) throw std::invalid_argument("scenario.payload: a mass is negative");
  }
  if (!(noise.sigma_x >= 0.0) || !(noise.sigma_theta >= 0.0)) {
    throw std::invalid_argument("scenario.noise: sigma_x and sigma_theta must be >= 0");
  }
  if (!(torque_limit > 0.0))
    throw std::invalid_argument("scenario.torque_limit must be > 0");
}

Scenario PaperScenario() { return Scenario{}; }

}  // namespace ampc
