#include "ampc/studies/engine/system_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <stdexcept>

#include "ampc/common/number_text.h"
#include "ampc/core/loops/metrics.h"
#include "ampc/models/plants/plant_simulation.h"
#include "ampc/studies/engine/interrupt.h"

namespace ampc {
namespace {

template <typename Specs>
int SignalIndexOf(const Specs& specs, const std::string& name) {
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (specs[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

std::string SystemVectorText(const Eigen::VectorXd& v) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + NumberText(v(i));
  return s + "]";
}

// Standard normal numbers from one seeded mt19937_64 stream by Box–Muller, as
// SensorNoise documents it: each pair draws two 64-bit words a, b, u₁ = ((a ≫ 11) +
// 1)·2⁻⁵³, u₂ = (b ≫ 11)·2⁻⁵³, r = √(−2 ln u₁), giving r cos 2πu₂ then r sin 2πu₂.
// mt19937_64 is fixed by the standard, so the numbers are the same on every platform.
class SystemNoiseStream {
 public:
  explicit SystemNoiseStream(std::uint64_t seed) : stream_(seed) {}
  double Next() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const std::uint64_t a = stream_();
    const std::uint64_t b = stream_();
    const double u1 = (static_cast<double>(a >> 11) + 1.0) * 0x1.0p-53;
    const double u2 = static_cast<double>(b >> 11) * 0x1.0p-53;
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * std::numbers::pi * u2);
    has_spare_ = true;
    return r * std::cos(2.0 * std::numbers::pi * u2);
  }

 private:
  std::mt19937_64 stream_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

// The reference of every output at t: the scheduled value, or the equilibrium's.
Eigen::VectorXd SystemReferences(const std::vector<int>& ref_index,
                                 const SystemScenario& scenario,
                                 const Eigen::VectorXd& y_eq, double t) {
  Eigen::VectorXd r = y_eq;
  for (Eigen::Index i = 0; i < r.size(); ++i) {
    const int j = ref_index[static_cast<std::size_t>(i)];
    if (j >= 0) r(i) = scenario.references[static_cast<std::size_t>(j)].second.At(t);
  }
  return r;
}

}  // namespace

SystemRunResult RunSystemLoop(const Plant& plant, const Eigen::VectorXd& p0,
                              const SystemScenario& scenario,
                              SystemController& controller) {
  scenario.Validate(plant);
  const auto& specs = plant.parameters();
  if (p0.size() != static_cast<Eigen::Index>(specs.size())) {
    throw std::invalid_argument("plant " + plant.name() + ": expected " +
                                std::to_string(specs.size()) + " parameters, got " +
                                std::to_string(p0.size()));
  }
  const auto start = std::chrono::steady_clock::now();
  const int nu = plant.nu(), ny = plant.ny();

  // Names resolved once.
  std::vector<int> ref_index(static_cast<std::size_t>(ny), -1);
  for (std::size_t j = 0; j < scenario.references.size(); ++j) {
    ref_index[static_cast<std::size_t>(SignalIndexOf(
        plant.outputs(), scenario.references[j].first))] = static_cast<int>(j);
  }
  Eigen::VectorXd sigma = Eigen::VectorXd::Zero(ny);
  for (const auto& [output, s] : scenario.noise)
    sigma(SignalIndexOf(plant.outputs(), output)) = s;
  std::vector<std::pair<int, const SignalSchedule*>> disturbances;
  for (const auto& [input, schedule] : scenario.disturbances) {
    disturbances.emplace_back(SignalIndexOf(plant.inputs(), input), &schedule);
  }
  std::vector<int> stepping;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (specs[i].steps) stepping.push_back(static_cast<int>(i));
  }
  std::vector<int> event_index;
  for (const ParameterEvent& e : scenario.events) {
    event_index.push_back(SignalIndexOf(specs, e.parameter));
  }

  const auto [x_eq, u_eq] = plant.Equilibrium(p0);
  const Eigen::VectorXd y_eq = plant.Outputs(x_eq, p0);
  Eigen::VectorXd x = x_eq;
  for (const auto& [state, value] : scenario.initial)
    x(SignalIndexOf(plant.states(), state)) = value;
  Eigen::VectorXd p = p0;

  const double ts = scenario.ts;
  const double tol = 1e-9 * ts;  // Times closer than this are the same instant.
  std::size_t next_event = 0;
  const auto apply_events_until = [&](double t) {
    while (next_event < scenario.events.size() &&
           scenario.events[next_event].t <= t + tol) {
      p(event_index[next_event]) = scenario.events[next_event].value;
      ++next_event;
    }
  };
  apply_events_until(0.0);

  SystemNoiseStream noise(scenario.seed);
  controller.Reset();
  SystemRunResult result;
  const std::size_t n = scenario.samples();
  result.rows.reserve(n);
  std::string failure, divergence;
  std::optional<double> failed_at, diverged_at;
  Eigen::VectorXd u_min, u_max;
  for (std::size_t k = 0; k < n; ++k) {
    ThrowIfInterrupted();
    const double t = static_cast<double>(k) * ts;
    failure = plant.Failure(x, p);
    if (!failure.empty()) {
      failed_at = t;
      break;
    }
    SystemRow row;
    row.t = t;
    row.x = x;
    row.y = plant.Outputs(x, p);
    row.y_meas = row.y;
    // Every output draws every sample (noisy or not), so that adding noise to one output
    // leaves the others' draws where they were.
    for (int i = 0; i < ny; ++i) row.y_meas(i) += sigma(i) * noise.Next();
    row.r = SystemReferences(ref_index, scenario, y_eq, t + 1e-9 * ts);
    row.scheduling.resize(static_cast<Eigen::Index>(stepping.size()));
    for (std::size_t i = 0; i < stepping.size(); ++i) {
      row.scheduling(static_cast<Eigen::Index>(i)) = p(stepping[i]);
    }
    row.controller = controller.Step(t, row.y_meas, row.r, row.scheduling);
    const Eigen::VectorXd& u = row.controller.u;
    if (u.size() != nu) {
      throw std::runtime_error("controller " + std::string(controller.name()) +
                               " returned " + std::to_string(u.size()) +
                               " inputs; plant " + plant.name() + " has " +
                               std::to_string(nu));
    }
    if (!u.allFinite()) {
      // Not logged: the row would carry the NaN into every metric.
      divergence = "step " + std::to_string(k) + " (t = " + NumberText(t) +
                   " s): the controller returned u = " + SystemVectorText(u) +
                   "; state x = " + SystemVectorText(x);
      diverged_at = t;
      break;
    }
    plant.InputLimits(p, &u_min, &u_max);
    row.u = u.cwiseMax(u_min).cwiseMin(u_max);
    row.at_limit =
        ((row.u.array() >= u_max.array()) || (row.u.array() <= u_min.array())).any();
    Eigen::VectorXd u_plant = row.u;
    for (const auto& [i, schedule] : disturbances)
      u_plant(i) += schedule->At(t + 1e-9 * ts);
    result.rows.push_back(std::move(row));

    // Integrate to the next sample, stopping at every parameter event in between.
    const double t_end = static_cast<double>(k + 1) * ts;
    double t_now = t;
    while (t_now < t_end - tol) {
      double t_next = t_end;
      if (next_event < scenario.events.size() &&
          scenario.events[next_event].t < t_end - tol) {
        t_next = scenario.events[next_event].t;
      }
      const double span = t_next - t_now;
      const int steps =
          std::max(1, static_cast<int>(std::ceil(span / scenario.integration.dt - 1e-9)));
      x = StepPlantRk4(plant, x, u_plant, p, span, steps);
      t_now = t_next;
      apply_events_until(t_now);
      if (!x.allFinite()) break;
    }
    if (!x.allFinite()) {
      divergence = "step " + std::to_string(k) + " (t = " + NumberText(t) +
                   " s): the state is not finite after integration; state before x = " +
                   SystemVectorText(result.rows.back().x);
      diverged_at = t;
      break;
    }
  }
  result.metrics = ComputeSystemMetrics(plant, result.rows, scenario, u_eq);
  result.metrics.failed = failed_at.has_value();
  result.metrics.failed_at = failed_at;
  result.metrics.failure = failed_at ? failure : std::string();
  result.metrics.diverged = diverged_at.has_value();
  result.metrics.diverged_at = diverged_at;
  result.metrics.divergence = divergence;
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

SystemMetrics ComputeSystemMetrics(const Plant& plant, const std::vector<SystemRow>& rows,
                                   const SystemScenario& scenario,
                                   const Eigen::VectorXd& u_eq) {
  SystemMetrics m;
  const int ny = plant.ny();
  for (const SignalSpec& s : plant.outputs()) m.outputs.push_back(s.name);
  m.iae.assign(static_cast<std::size_t>(ny), 0.0);
  m.ise.assign(static_cast<std::size_t>(ny), 0.0);
  m.mae.assign(static_cast<std::size_t>(ny), 0.0);
  m.samples = rows.size();
  if (rows.empty()) return m;
  const double ts = scenario.ts;

  std::vector<std::vector<double>> y(static_cast<std::size_t>(ny));
  std::size_t saturated = 0;
  std::vector<double> qp_times;
  for (const SystemRow& r : rows) {
    for (int i = 0; i < ny; ++i) {
      const double e = r.r(i) - r.y(i);
      auto si = static_cast<std::size_t>(i);
      m.iae[si] += std::abs(e) * ts;
      m.ise[si] += e * e * ts;
      m.mae[si] = std::max(m.mae[si], std::abs(e));
      y[si].push_back(r.y(i));
    }
    const Eigen::VectorXd du = r.u - u_eq;
    m.isci += du.squaredNorm() * ts;
    m.peak_u = std::max(m.peak_u, du.size() ? du.cwiseAbs().maxCoeff() : 0.0);
    if (r.at_limit) ++saturated;
    if (r.controller.has_qp) {
      ++m.qp_steps;
      qp_times.push_back(r.controller.qp_time_us);
      if (r.controller.fallback) ++m.fallbacks;
    }
  }
  m.saturation_fraction =
      static_cast<double>(saturated) / static_cast<double>(rows.size());

  // iae_total: each output's IAE over its scale — the largest reference step of that
  // output (a change between breakpoints, or the initial offset |r(0) − y(0)|), else its
  // noise σ, else 1 — so that the figure does not change with the outputs' units.
  for (int i = 0; i < ny; ++i) {
    const std::string& name = m.outputs[static_cast<std::size_t>(i)];
    double scale = std::abs(rows.front().r(i) - rows.front().y(i));
    for (const auto& [output, schedule] : scenario.references) {
      if (output != name) continue;
      for (std::size_t j = 1; j < schedule.points.size(); ++j) {
        scale = std::max(
            scale, std::abs(schedule.points[j].second - schedule.points[j - 1].second));
      }
    }
    if (!(scale > 0.0)) {
      for (const auto& [output, s] : scenario.noise) {
        if (output == name) scale = s;
      }
    }
    if (!(scale > 0.0)) scale = 1.0;
    m.iae_total += m.iae[static_cast<std::size_t>(i)] / scale;
  }

  // Every event (a reference change, a parameter event, a disturbance change) as a
  // sample index, sorted: a step's settling window ends at the next one.
  const auto index_of = [ts](double t) {
    return static_cast<std::size_t>(std::llround(std::ceil(t / ts - 1e-9)));
  };
  std::vector<std::size_t> events;
  const auto add_changes = [&](const SignalSchedule& s) {
    for (std::size_t j = 1; j < s.points.size(); ++j) {
      if (s.linear || s.points[j].second != s.points[j - 1].second) {
        events.push_back(index_of(s.points[j].first));
      }
    }
  };
  for (const auto& [output, s] : scenario.references) add_changes(s);
  for (const auto& [input, s] : scenario.disturbances) add_changes(s);
  for (const ParameterEvent& e : scenario.events) events.push_back(index_of(e.t));
  std::sort(events.begin(), events.end());
  const auto next_event = [&](std::size_t after) {
    for (std::size_t e : events) {
      if (e > after) return std::min(e, rows.size());
    }
    return rows.size();
  };
  for (const auto& [output, s] : scenario.references) {
    if (s.linear) continue;  // Ramps have no step to settle after.
    const int i = SignalIndexOf(plant.outputs(), output);
    for (std::size_t j = 1; j < s.points.size(); ++j) {
      if (s.points[j].second == s.points[j - 1].second) continue;
      const std::string key = output + "@" + NumberText(s.points[j].first);
      const std::size_t begin = index_of(s.points[j].first);
      const std::size_t end = next_event(begin);
      if (i < 0 || begin >= rows.size() || end <= begin) {
        m.settling_s.emplace_back(key, std::nullopt);
        continue;
      }
      m.settling_s.emplace_back(
          key, SettlingTime(y[static_cast<std::size_t>(i)], ts, begin, end,
                            s.points[j - 1].second, s.points[j].second));
    }
  }
  if (!qp_times.empty()) {
    m.qp_time_median_us = Quantile(qp_times, 0.5);
    m.qp_time_p99_us = Quantile(qp_times, 0.99);
    m.qp_time_max_us = *std::max_element(qp_times.begin(), qp_times.end());
  }
  return m;
}

}  // namespace ampc
