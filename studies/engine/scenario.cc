#include "ampc/studies/engine/scenario.h"

#include <cmath>
#include <stdexcept>

#include "ampc/common/limits.h"
#include "ampc/common/number_text.h"

namespace ampc {

std::size_t Scenario::samples() const {
  return static_cast<std::size_t>(std::llround(duration / ts));
}

void Scenario::Validate() const {
  if (!(duration > 0.0) || !std::isfinite(duration)) {
    throw std::invalid_argument("scenario.duration must be > 0");
  }
  if (!(ts > 0.0) || !std::isfinite(ts))
    throw std::invalid_argument("scenario.ts must be > 0");
  if (duration / ts > kMaxScenarioSamples) {
    throw std::invalid_argument("scenario.duration is " + RoundTripText(duration / ts) +
                                " samples of ts: at most " +
                                RoundTripText(kMaxScenarioSamples) +
                                " (the samples limit)");
  }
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
  if (initial_deg.empty()) throw std::invalid_argument("scenario.initial_deg is empty");
  try {
    noise.Validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("scenario.noise.") + e.what());
  }
  if (!(torque_limit > 0.0))
    throw std::invalid_argument("scenario.torque_limit must be > 0");
}

Scenario PaperScenario() { return Scenario{}; }

}  // namespace ampc
