#include "ampc/studies/engine/system_scenario.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <set>

#include "ampc/common/limits.h"
#include "ampc/common/number_text.h"

namespace ampc {
namespace {

// "a, b, c" of the names of `signals`.
template <typename Specs>
std::string SpecNameList(const Specs& specs) {
  std::string s;
  for (const auto& spec : specs) s += (s.empty() ? "" : ", ") + spec.name;
  return s;
}

template <typename Specs>
bool SpecHasName(const Specs& specs, const std::string& name) {
  return std::any_of(specs.begin(), specs.end(),
                     [&](const auto& spec) { return spec.name == name; });
}

// Throws for a name given twice in a (name, value) list of `section`.
template <typename Pairs>
void CheckUniqueNames(const Pairs& pairs, const std::string& section) {
  std::set<std::string> seen;
  for (const auto& [name, value] : pairs) {
    if (!seen.insert(name).second) {
      throw ScenarioFieldError(section + "." + name, "given twice");
    }
  }
}

}  // namespace

double SignalSchedule::At(double t) const {
  if (points.empty()) return 0.0;
  // The first point with t_i > t.
  const auto after = std::upper_bound(
      points.begin(), points.end(), t,
      [](double time, const std::pair<double, double>& p) { return time < p.first; });
  if (after == points.begin()) return points.front().second;
  const auto before = std::prev(after);
  if (!linear || after == points.end()) return before->second;
  const double w = (t - before->first) / (after->first - before->first);
  return before->second + w * (after->second - before->second);
}

void SignalSchedule::Validate(const std::string& what) const {
  if (points.empty()) throw ScenarioFieldError(what, "the schedule is empty");
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!std::isfinite(points[i].first) || !std::isfinite(points[i].second)) {
      throw ScenarioFieldError(what, "point " + std::to_string(i) + " is not finite");
    }
    if (i > 0 && !(points[i].first > points[i - 1].first)) {
      throw ScenarioFieldError(what,
                               "times must increase (point " + std::to_string(i) + ")");
    }
  }
}

std::size_t SystemScenario::samples() const {
  return static_cast<std::size_t>(std::llround(duration / ts));
}

void SystemScenario::Validate(const Plant& plant) const {
  if (!(duration > 0.0) || !std::isfinite(duration)) {
    throw ScenarioFieldError("scenario.duration", "must be > 0");
  }
  if (!(ts > 0.0) || !std::isfinite(ts)) {
    throw ScenarioFieldError("scenario.ts", "must be > 0");
  }
  if (duration / ts > kMaxScenarioSamples) {
    throw ScenarioFieldError("scenario.duration", "is " + RoundTripText(duration / ts) +
                                                      " samples of ts: at most " +
                                                      RoundTripText(kMaxScenarioSamples) +
                                                      " (the samples limit)");
  }
  if (samples() == 0 ||
      std::abs(static_cast<double>(samples()) * ts - duration) > 1e-9 * duration) {
    throw ScenarioFieldError("scenario.duration", "must be a whole number of samples ts");
  }
  if (integration.integrator != IntegratorKind::kRk4) {
    throw ScenarioFieldError("scenario.integration.integrator",
                             "only rk4 integrates a plant of the table");
  }
  if (!(integration.dt > 0.0) || !(integration.dt <= ts)) {
    throw ScenarioFieldError("scenario.integration.dt", "must be in (0, ts]");
  }

  CheckUniqueNames(references, "scenario.references");
  for (const auto& [output, schedule] : references) {
    const std::string field = "scenario.references." + output;
    if (!SpecHasName(plant.outputs(), output)) {
      throw ScenarioFieldError(
          field, "unknown output (outputs: " + SpecNameList(plant.outputs()) + ")");
    }
    schedule.Validate(field);
  }

  const auto& specs = plant.parameters();
  for (std::size_t i = 0; i < events.size(); ++i) {
    const ParameterEvent& e = events[i];
    const std::string field = "scenario.events[" + std::to_string(i) + "]";
    if (!std::isfinite(e.t) || e.t < 0.0 || e.t > duration) {
      throw ScenarioFieldError(field,
                               "time " + NumberText(e.t) + " is outside [0, duration]");
    }
    if (i > 0 && e.t < events[i - 1].t) {
      throw ScenarioFieldError(field, "events must be in time order");
    }
    const auto spec = std::find_if(specs.begin(), specs.end(),
                                   [&](const auto& s) { return s.name == e.parameter; });
    if (spec == specs.end()) {
      throw ScenarioFieldError(field, "unknown parameter '" + e.parameter +
                                          "' (parameters: " + SpecNameList(specs) + ")");
    }
    if (!spec->steps) {
      std::string stepping;
      for (const auto& s : specs) {
        if (s.steps) stepping += (stepping.empty() ? "" : ", ") + s.name;
      }
      throw ScenarioFieldError(field, "parameter '" + e.parameter +
                                          "' may not step during a run (stepping: " +
                                          (stepping.empty() ? "none" : stepping) + ")");
    }
    const bool below =
        spec->min_exclusive ? !(e.value > spec->min) : !(e.value >= spec->min);
    if (!std::isfinite(e.value) || below || !(e.value <= spec->max)) {
      throw ScenarioFieldError(field, "value " + NumberText(e.value) + " of '" +
                                          e.parameter + "' is outside its valid range");
    }
  }

  CheckUniqueNames(noise, "scenario.noise");
  for (const auto& [output, sigma] : noise) {
    const std::string field = "scenario.noise." + output;
    if (!SpecHasName(plant.outputs(), output)) {
      throw ScenarioFieldError(
          field, "unknown output (outputs: " + SpecNameList(plant.outputs()) + ")");
    }
    if (!std::isfinite(sigma) || sigma < 0.0) {
      throw ScenarioFieldError(field, "must be a finite number >= 0");
    }
  }

  CheckUniqueNames(initial, "scenario.initial");
  for (const auto& [state, value] : initial) {
    const std::string field = "scenario.initial." + state;
    if (!SpecHasName(plant.states(), state)) {
      throw ScenarioFieldError(
          field, "unknown state (states: " + SpecNameList(plant.states()) + ")");
    }
    if (!std::isfinite(value)) throw ScenarioFieldError(field, "is not finite");
  }

  CheckUniqueNames(disturbances, "scenario.disturbances");
  for (const auto& [input, schedule] : disturbances) {
    const std::string field = "scenario.disturbances." + input;
    if (!SpecHasName(plant.inputs(), input)) {
      throw ScenarioFieldError(
          field, "unknown input (inputs: " + SpecNameList(plant.inputs()) + ")");
    }
    schedule.Validate(field);
  }
}

}  // namespace ampc
