#include "ampc/studies/engine/closed_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numbers>
#include <stdexcept>

#include "ampc/common/number_text.h"
#include "ampc/core/loops/metrics.h"
#include "ampc/studies/engine/interrupt.h"

namespace ampc {
namespace {

std::string VectorText(const Eigen::VectorXd& v) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + NumberText(v(i));
  return s + "]";
}

// What RunMetrics::divergence says of step k from the state `s`.
std::string Divergence(std::size_t k, const PlantSample& s, const std::string& why) {
  return "step " + std::to_string(k) + " (t = " + NumberText(s.t) + " s): " + why +
         "; state q = " + VectorText(s.joints.q) + ", q_dot = " + VectorText(s.joints.qd);
}

// The q-quantile of `values`, 0 for none.
double QuantileOf(const std::vector<double>& values, double q) {
  return values.empty() ? 0.0 : Quantile(values, q);
}

}  // namespace

const char* ToString(ComputeMode mode) {
  switch (mode) {
    case ComputeMode::kNone:
      return "none";
    case ComputeMode::kMeasured:
      return "measured";
    case ComputeMode::kModel:
      return "model";
  }
  return "none";
}

ComputeMode ParseComputeMode(const std::string& name) {
  if (name == "none") return ComputeMode::kNone;
  if (name == "measured") return ComputeMode::kMeasured;
  if (name == "model") return ComputeMode::kModel;
  throw std::invalid_argument("unknown compute mode '" + name +
                              "' (expected none, measured or model)");
}

double ComputeSettings::TimeOf(const std::string& controller) const {
  if (auto it = times.find(controller); it != times.end()) return it->second;
  if (auto it = times.find("default"); it != times.end()) return it->second;
  throw std::invalid_argument("simulation.compute_time: no time for controller '" +
                              controller + "' and no default");
}

ClosedLoopResult RunClosedLoop(const PlantParameters& params, const Scenario& scenario,
                               CascadeController& controller,
                               const PlantIntegration& integration,
                               const QpCapture& capture) {
  if (capture.steps < 0 || capture.every < 1) {
    throw std::invalid_argument("QpCapture: steps must be >= 0 and every >= 1");
  }
  scenario.Validate();
  const auto start = std::chrono::steady_clock::now();
  PlantParameters p = params;
  p.torque_limit = scenario.torque_limit;
  p.payload = scenario.payload.At(0.0);
  const int n_links = p.num_links();
  if (static_cast<int>(scenario.initial_deg.size()) != n_links) {
    throw std::invalid_argument("scenario.initial_deg: expected " +
                                std::to_string(n_links) +
                                " angles (one per link of the plant), got " +
                                std::to_string(scenario.initial_deg.size()));
  }
  SimulatorSettings settings;
  settings.plant =
      scenario.plant == "rigid" ? PlantFidelity::kRigid : PlantFidelity::kFull;
  settings.integrator = integration.integrator;
  settings.ts = scenario.ts;
  settings.dt = integration.dt;
  settings.dopri.rel_tol = integration.rtol;
  settings.dopri.abs_tol = integration.rtol * 1e-3;
  settings.noise = scenario.noise;
  JointState initial;
  initial.q = Eigen::VectorXd::Zero(p.num_coordinates());
  initial.qd = Eigen::VectorXd::Zero(p.num_coordinates());
  for (int i = 0; i < n_links; ++i) {
    initial.q(1 + i) =
        scenario.initial_deg[static_cast<std::size_t>(i)] * std::numbers::pi / 180.0;
  }
  PlantSimulator sim(p, settings, initial, scenario.payload);
  const ComputeMode mode = integration.compute.mode;
  const double model_time =
      mode == ComputeMode::kModel
          ? integration.compute.TimeOf(std::string(controller.name()))
          : 0.0;
  // The grid the delay is rounded up to: the RK4 step (rk45: the same grid of dt).
  const double steps_per_sample =
      std::max(1.0, std::ceil(scenario.ts / integration.dt - 1e-9));
  const double grid = scenario.ts / steps_per_sample;
  double applied = 0.0;  // The torque the plant holds (the motor starts at none).
  controller.Reset();

  ClosedLoopResult result;
  result.num_links = n_links;
  const std::size_t n = scenario.samples();
  result.rows.reserve(n);
  std::string divergence;
  std::optional<double> diverged_at;
  for (std::size_t k = 0; k < n; ++k) {
    ThrowIfInterrupted();
    const double t = static_cast<double>(k) * scenario.ts;
    const PlantSample s = sim.Sample();
    const PlantMeasurement m = sim.Measure();
    p.payload = s.payload;
    CascadeMeasurement cm;
    cm.t = t;
    cm.x_ref = scenario.reference.At(t + 1e-9 * scenario.ts);
    cm.x = m.x;
    cm.theta = m.theta_cog;
    cm.rho = p.rho();
    ClosedLoopRow row;
    const auto step_start = std::chrono::steady_clock::now();
    row.controller = controller.Step(cm);
    row.step_wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - step_start)
            .count();
    if (row.controller.has_qp && k % static_cast<std::size_t>(capture.every) == 0 &&
        result.qps.size() < static_cast<std::size_t>(capture.steps)) {
      if (const QpProblem* qp = controller.last_qp()) {
        result.qps.push_back({k, *qp});
      }
    }
    row.t = t;
    row.q = s.joints.q;
    row.qd = s.joints.qd;
    row.theta_cog = s.theta_cog;
    row.payload = s.payload;
    row.rho = cm.rho;
    row.u = sim.Saturate(row.controller.torque);
    // The step's charged delay, in integrator steps (none: 0).
    double delay_steps = 0.0;
    if (mode != ComputeMode::kNone) {
      row.compute_s = mode == ComputeMode::kModel ? model_time : row.step_wall_s;
      delay_steps = std::max(0.0, std::ceil(row.compute_s / grid - 1e-9));
      row.delay_s = delay_steps >= steps_per_sample
                        ? std::numeric_limits<double>::quiet_NaN()
                        : delay_steps * grid;
      if (delay_steps > 0.0) row.u = applied;  // The new move comes later (or never).
    }
    row.x_ref = cm.x_ref;
    row.theta_ref = row.controller.theta_ref;
    row.x_meas = m.x;
    row.theta_meas = m.theta_cog;
    const double torque = row.controller.torque;
    if (!std::isfinite(torque)) {
      // Not logged: the row would carry the NaN into every metric.
      divergence =
          Divergence(k, s, "the controller returned torque " + NumberText(torque));
      diverged_at = t;
      break;
    }
    result.rows.push_back(std::move(row));
    if (sim.fallen()) break;
    try {
      if (delay_steps == 0.0) {
        sim.Step(torque);
        applied = sim.Saturate(torque);
      } else if (delay_steps >= steps_per_sample) {
        sim.Step(applied);  // Late: the move is dropped, the previous torque held.
      } else {
        sim.Step(applied, delay_steps * grid, torque);
        applied = sim.Saturate(torque);
      }
    } catch (const std::runtime_error& e) {  // the integrator met a non-finite state
      divergence = Divergence(k, s, e.what());
      diverged_at = t;
      break;
    }
    if (sim.fallen()) break;
  }
  std::optional<double> fell_at;
  if (sim.fallen()) fell_at = sim.fell_at();
  result.metrics = ComputeRunMetrics(result.rows, scenario, sim.fallen(), fell_at);
  result.metrics.diverged = diverged_at.has_value();
  result.metrics.diverged_at = diverged_at;
  result.metrics.divergence = divergence;
  std::vector<double> wall, charged, delays;
  for (const ClosedLoopRow& r : result.rows) {
    wall.push_back(r.step_wall_s * 1e6);
    charged.push_back(r.compute_s * 1e6);
    if (std::isnan(r.delay_s)) {
      ++result.metrics.deadline_misses;
    } else {
      delays.push_back(r.delay_s * 1e6);
    }
  }
  RunMetrics& m = result.metrics;
  m.step_wall_median_us = QuantileOf(wall, 0.5);
  m.step_wall_p99_us = QuantileOf(wall, 0.99);
  m.step_wall_max_us = QuantileOf(wall, 1.0);
  if (mode != ComputeMode::kNone) {
    m.compute_charged = true;
    m.compute_median_us = QuantileOf(charged, 0.5);
    m.compute_p99_us = QuantileOf(charged, 0.99);
    m.compute_max_us = QuantileOf(charged, 1.0);
    m.delay_median_us = QuantileOf(delays, 0.5);
    m.delay_p99_us = QuantileOf(delays, 0.99);
    m.delay_max_us = QuantileOf(delays, 1.0);
  }
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

std::vector<RhoEstimateWindow> RhoEstimateErrors(const std::vector<ClosedLoopRow>& rows,
                                                 double settle_s) {
  std::vector<RhoEstimateWindow> windows;
  std::size_t begin = 0;
  while (begin < rows.size()) {
    std::size_t end = begin + 1;
    while (end < rows.size() && rows[end].payload == rows[begin].payload) ++end;
    RhoEstimateWindow w;
    w.rho = rows[begin].rho;
    w.from = rows[begin].t + settle_s;
    std::size_t scored = 0;
    for (std::size_t k = begin; k < end; ++k) {
      const ClosedLoopRow& r = rows[k];
      if (std::isnan(r.controller.rho_hat)) return {};
      const double e = std::abs(r.controller.rho_hat - r.rho) / r.rho;
      if (e > 0.1) {
        w.within_10_percent_from.reset();
      } else if (!w.within_10_percent_from) {
        w.within_10_percent_from = r.t;
      }
      if (r.t < w.from - 1e-9) continue;
      w.max_relative_error = std::max(w.max_relative_error, e);
      w.mean_relative_error += e;
      w.to = r.t;
      ++scored;
    }
    if (scored > 0) {
      w.mean_relative_error /= static_cast<double>(scored);
      windows.push_back(w);
    }
    begin = end;
  }
  return windows;
}

RunMetrics ComputeRunMetrics(const std::vector<ClosedLoopRow>& rows,
                             const Scenario& scenario, bool fell,
                             std::optional<double> fell_at) {
  RunMetrics m;
  m.fell = fell;
  m.fell_at = fell_at;
  m.samples = rows.size();
  if (rows.empty()) return m;
  const double ts = scenario.ts;
  std::vector<double> ex, eth, u, x;
  ex.reserve(rows.size());
  eth.reserve(rows.size());
  u.reserve(rows.size());
  x.reserve(rows.size());
  std::size_t saturated = 0;
  std::vector<double> qp_times;
  std::map<std::string, std::size_t> status_counts;
  for (const ClosedLoopRow& r : rows) {
    ex.push_back(r.x_ref - r.x());
    eth.push_back(r.theta_ref - r.theta_cog);
    u.push_back(r.u);
    x.push_back(r.x());
    m.peak_theta = std::max(m.peak_theta, std::abs(r.theta_cog));
    m.peak_u = std::max(m.peak_u, std::abs(r.u));
    if (std::abs(r.u) >= scenario.torque_limit * (1.0 - 1e-12)) ++saturated;
    if (r.controller.has_qp) {
      ++m.qp_steps;
      qp_times.push_back(r.controller.qp_time_us);
      ++status_counts[std::string(to_string(r.controller.qp_status))];
      if (r.controller.fallback) ++m.fallbacks;
      if (r.controller.rho_clamped) ++m.rho_clamped_samples;
    }
  }
  const ErrorMetrics mx = ComputeErrorMetrics(ex, ts);
  const ErrorMetrics mt = ComputeErrorMetrics(eth, ts);
  m.iae_x = mx.iae;
  m.ise_x = mx.ise;
  m.mae_x = mx.mae;
  m.iae_theta = mt.iae;
  m.ise_theta = mt.ise;
  m.mae_theta = mt.mae;
  m.isci = ComputeIsci(u, ts);
  m.saturation_fraction =
      static_cast<double>(saturated) / static_cast<double>(rows.size());

  // Every event (a reference or payload change) as a sample index, sorted.
  std::vector<std::size_t> events;
  const auto index_of = [ts](double t) {
    return static_cast<std::size_t>(std::llround(t / ts));
  };
  const auto& ref = scenario.reference.points;
  const auto& pay = scenario.payload.points;
  for (std::size_t i = 1; i < ref.size(); ++i) {
    if (ref[i].second != ref[i - 1].second) events.push_back(index_of(ref[i].first));
  }
  for (std::size_t i = 1; i < pay.size(); ++i) {
    if (pay[i].second != pay[i - 1].second) events.push_back(index_of(pay[i].first));
  }
  std::sort(events.begin(), events.end());
  const auto next_event = [&](std::size_t after) {
    for (std::size_t e : events) {
      if (e > after) return std::min(e, rows.size());
    }
    return rows.size();
  };
  for (std::size_t k = events.empty() ? rows.size() : events.front(); k < rows.size();
       ++k) {
    m.peak_theta_after_start =
        std::max(m.peak_theta_after_start, std::abs(rows[k].theta_cog));
  }

  // Settling time of each position step, over the window until the next event.
  for (std::size_t i = 1; i < ref.size(); ++i) {
    if (ref[i].second == ref[i - 1].second) continue;
    const std::size_t begin = index_of(ref[i].first);
    const std::size_t end = next_event(begin);
    if (begin >= rows.size() || end <= begin) {
      m.settling_s.push_back(std::nullopt);
      continue;
    }
    m.settling_s.push_back(
        SettlingTime(x, ts, begin, end, ref[i - 1].second, ref[i].second));
  }
  // The response to each payload change, over a fixed window cut at the next event.
  for (std::size_t i = 1; i < pay.size(); ++i) {
    if (pay[i].second == pay[i - 1].second) continue;
    const std::size_t begin = index_of(pay[i].first);
    if (begin >= rows.size()) break;
    const std::size_t end =
        std::min(next_event(begin), begin + index_of(kPayloadWindowS));
    PayloadResponse p;
    p.t = pay[i].first;
    p.window_s = static_cast<double>(end - begin) * ts;
    std::vector<double> worst(rows.size(), 0.0);
    for (std::size_t k = begin; k < end; ++k) {
      p.peak_excursion_x = std::max(p.peak_excursion_x, std::abs(ex[k]));
      p.iae_x += std::abs(ex[k]) * ts;
      p.iae_theta += std::abs(eth[k]) * ts;
      worst[k] =
          std::max(std::abs(ex[k]) / 0.02, std::abs(eth[k]) / (std::numbers::pi / 180.0));
    }
    p.recovery_s = RecoveryTime(worst, ts, begin, end, 1.0);
    m.payload_peak_x = std::max(m.payload_peak_x, p.peak_excursion_x);
    m.payload_iae_x += p.iae_x;
    m.payload.push_back(p);
  }
  if (!m.payload.empty()) m.payload_recovery_s = m.payload.front().recovery_s;
  if (!qp_times.empty()) {
    m.qp_time_median_us = Quantile(qp_times, 0.5);
    m.qp_time_p99_us = Quantile(qp_times, 0.99);
    m.qp_time_max_us = *std::max_element(qp_times.begin(), qp_times.end());
  }
  for (const auto& [status, count] : status_counts)
    m.qp_status_counts.emplace_back(status, count);
  return m;
}

}  // namespace ampc
