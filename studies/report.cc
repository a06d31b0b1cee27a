#include "ampc/studies/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

namespace ampc {

namespace {

using Json = nlohmann::ordered_json;

// The paper's Tables 2, 4, 7 and 9 (spec/paper-study.md, "The paper's figures").
struct PaperColumn {
  const char* name;
  double iae_x, iae_theta, ise_x, ise_theta, mae_x, mae_theta, isci;
};
constexpr PaperColumn kPaper[] = {
    {"pid_pid", 70.5, 6.533, 64.73, 7.444, 0.01367, 0.0287, 8.137e5},
    {"lqg_lqg", 16.82, 6.228, 10.65, 3.351, 6.073e-4, 1.584e-4, 3.513e4},
    {"fbl_lqg", 21.6, 11.83, 12.18, 4.432, 9.495e-3, 2.436e-4, 1.053e4},
    {"ampc_lqg", 12.83, 6.07, 7.252, 3.398, 5.635e-4, 0.07377, 1.232e5},
};

const PaperColumn* PaperFor(const std::string& name) {
  for (const PaperColumn& c : kPaper) {
    if (name == c.name) return &c;
  }
  return nullptr;
}

std::string Label(const std::string& name) { return ControllerLabel(name); }

std::string Num(double v) {
  if (!std::isfinite(v)) return "—";
  char buf[64];
  const double a = std::abs(v);
  if (a != 0.0 && (a < 1e-3 || a >= 1e5)) {
    std::snprintf(buf, sizeof buf, "%.3e", v);
  } else {
    std::snprintf(buf, sizeof buf, "%.4g", v);
  }
  return buf;
}

std::string Opt(const std::optional<double>& v, const char* unit = " s") {
  return v ? Num(*v) + unit : std::string("not reached");
}

const StudyRun* Find(const std::vector<StudyRun>& runs, const std::string& name) {
  for (const StudyRun& r : runs) {
    if (r.name == name) return &r;
  }
  return nullptr;
}

Json OptJson(const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); }

// Checks that `metric` orders the named controllers strictly increasing.
OrderingCheck CheckOrder(const std::vector<StudyRun>& runs,
                         const std::vector<std::string>& order, const char* metric_name,
                         double RunMetrics::*metric) {
  OrderingCheck c;
  std::string claim;
  for (const std::string& n : order) claim += (claim.empty() ? "" : " < ") + Label(n);
  c.claim = std::string("position ") + metric_name + ": " + claim;
  std::vector<std::pair<double, std::string>> values;
  for (const std::string& n : order) {
    const StudyRun* r = Find(runs, n);
    if (r == nullptr || r->result.metrics.fell) {
      c.testable = false;
      c.observed = Label(n) + (r == nullptr ? " did not run" : " fell");
      return c;
    }
    values.emplace_back(r->result.metrics.*metric, n);
  }
  c.holds = true;
  for (std::size_t i = 1; i < values.size(); ++i) {
    c.holds = c.holds && values[i - 1].first < values[i].first;
  }
  std::vector<std::pair<double, std::string>> sorted = values;
  std::sort(sorted.begin(), sorted.end());
  std::string observed;
  for (const auto& [v, n] : sorted) {
    observed += (observed.empty() ? "" : " < ") + Label(n) + " (" + Num(v) + ")";
  }
  c.observed = observed;
  return c;
}

}  // namespace

std::vector<OrderingCheck> CheckPaperOrderings(const std::vector<StudyRun>& runs) {
  const std::vector<std::string> order = {"ampc_lqg", "lqg_lqg", "fbl_lqg", "pid_pid"};
  std::vector<OrderingCheck> checks;
  checks.push_back(CheckOrder(runs, order, "IAE", &RunMetrics::iae_x));
  checks.push_back(CheckOrder(runs, order, "ISE", &RunMetrics::ise_x));

  OrderingCheck recovery;
  recovery.claim =
      "AMPC/LQG recovers from the payload step best (shortest recovery time)";
  {
    std::vector<std::pair<double, std::string>> times;
    bool ampc_ok = false;
    std::string observed;
    for (const std::string& n : order) {
      const StudyRun* r = Find(runs, n);
      if (r == nullptr) continue;
      const auto& t = r->result.metrics.payload_recovery_s;
      observed += (observed.empty() ? "" : "; ") + Label(n) + " " + Opt(t);
      if (t && !r->result.metrics.fell) {
        times.emplace_back(*t, n);
        if (n == "ampc_lqg") ampc_ok = true;
      }
    }
    recovery.observed = observed;
    recovery.testable = Find(runs, "ampc_lqg") != nullptr && times.size() >= 2;
    if (recovery.testable) {
      std::sort(times.begin(), times.end());
      recovery.holds = ampc_ok && times.front().second == "ampc_lqg";
    }
  }
  checks.push_back(recovery);

  OrderingCheck effort;
  effort.claim = "PID/PID needs the most control effort (largest ISCI)";
  {
    std::vector<std::pair<double, std::string>> isci;
    for (const std::string& n : order) {
      if (const StudyRun* r = Find(runs, n)) isci.emplace_back(r->result.metrics.isci, n);
    }
    std::sort(isci.begin(), isci.end());
    std::string observed;
    for (const auto& [v, n] : isci) {
      observed += (observed.empty() ? "" : " < ") + Label(n) + " (" + Num(v) + ")";
    }
    effort.observed = observed;
    effort.testable = Find(runs, "pid_pid") != nullptr && isci.size() >= 2;
    effort.holds = effort.testable && isci.back().second == "pid_pid";
  }
  checks.push_back(effort);
  return checks;
}

std::string MetricsJson(const Scenario& s, const std::vector<StudyRun>& runs) {
  Json scenario;
  scenario["duration"] = s.duration;
  scenario["ts"] = s.ts;
  scenario["plant"] = s.plant;
  scenario["initial_deg"] = s.initial_deg;
  Json ref = Json::array();
  for (const auto& [t, v] : s.reference.points) ref.push_back({t, v});
  scenario["reference"] = ref;
  Json pay = Json::array();
  for (const auto& [t, v] : s.payload.points) pay.push_back({t, v});
  scenario["payload"] = pay;
  scenario["noise"] = {{"seed", s.noise.seed},
                       {"sigma_x", s.noise.sigma_x},
                       {"sigma_theta", s.noise.sigma_theta}};
  scenario["torque_limit"] = s.torque_limit;

  Json controllers = Json::object();
  for (const StudyRun& r : runs) {
    const RunMetrics& m = r.result.metrics;
    Json c;
    c["iae_x"] = m.iae_x;
    c["ise_x"] = m.ise_x;
    c["mae_x"] = m.mae_x;
    c["iae_theta"] = m.iae_theta;
    c["ise_theta"] = m.ise_theta;
    c["mae_theta"] = m.mae_theta;
    c["isci"] = m.isci;
    c["fell"] = m.fell;
    c["fell_at"] = OptJson(m.fell_at);
    c["peak_theta"] = m.peak_theta;
    c["peak_u"] = m.peak_u;
    c["saturation_fraction"] = m.saturation_fraction;
    Json settling = Json::array();
    for (const auto& t : m.settling_s) settling.push_back(OptJson(t));
    c["settling_time_s"] = settling;
    c["payload_recovery_s"] = OptJson(m.payload_recovery_s);
    c["samples"] = m.samples;
    if (m.qp_steps > 0) {
      Json counts = Json::object();
      for (const auto& [status, n] : m.qp_status_counts) counts[status] = n;
      c["qp_status_counts"] = counts;
      c["qp_fallbacks"] = m.fallbacks;
      c["rho_clamped_samples"] = m.rho_clamped_samples;
    }
    controllers[r.name] = c;
  }
  Json root;
  root["scenario"] = scenario;
  root["controllers"] = controllers;
  return root.dump(2) + "\n";
}

std::string TimingJson(const std::vector<StudyRun>& runs) {
  Json root = Json::object();
  for (const StudyRun& r : runs) {
    Json c;
    c["wall_time_s"] = r.result.wall_time_s;
    if (r.result.metrics.qp_steps > 0) {
      c["qp_time_median_us"] = r.result.metrics.qp_time_median_us;
      c["qp_time_p99_us"] = r.result.metrics.qp_time_p99_us;
      c["qp_time_max_us"] = r.result.metrics.qp_time_max_us;
    }
    root[r.name] = c;
  }
  return root.dump(2) + "\n";
}

std::string ReportMarkdown(const Scenario& s, const std::string& config_source,
                           const std::vector<StudyRun>& runs,
                           const std::vector<std::string>& figures) {
  std::ostringstream md;
  md << "# ampc study: the paper's comparison on the " << s.plant << " plant\n\n";
  md << "Scenario: " << Num(s.duration) << " s at Ts = " << Num(s.ts)
     << " s; position reference";
  for (const auto& [t, v] : s.reference.points)
    md << " (" << Num(t) << " s → " << Num(v) << " m)";
  md << "; payload";
  for (const auto& [t, v] : s.payload.points)
    md << " (" << Num(t) << " s → " << Num(v) << " kg)";
  md << "; sensor noise σ_x = " << Num(s.noise.sigma_x)
     << " m, σ_θ = " << Num(s.noise.sigma_theta) << " rad, seed " << s.noise.seed
     << "; |τ_w| ≤ " << Num(s.torque_limit) << " N·m. Configuration: "
     << (config_source.empty() ? std::string("built-in paper defaults") : config_source)
     << ".\n\n";
  md << "Metrics over the control samples (spec/paper-study.md): IAE = Σ|e|·Ts, "
        "ISE = Σe²·Ts, MAE = mean |e|, ISCI = Σu²·Ts, with e_x = x_ref − x (m) and "
        "e_θ = θ_ref − θ_cog (rad), u the applied torque (N·m). The paper does not give "
        "its "
        "units, reference or MAE definition, so absolute values differ: compare "
        "orderings.\n\n";

  md << "## Metrics beside the paper's Tables 2, 4, 7 and 9\n\n";
  md << "| metric |";
  for (const StudyRun& r : runs) md << " " << Label(r.name) << " |";
  md << "\n|---|";
  for (std::size_t i = 0; i < runs.size(); ++i) md << "---|";
  md << "\n";
  struct Row {
    const char* label;
    double RunMetrics::*ours;
    double PaperColumn::*paper;
  };
  const Row rows[] = {
      {"IAE x", &RunMetrics::iae_x, &PaperColumn::iae_x},
      {"IAE θ_cog", &RunMetrics::iae_theta, &PaperColumn::iae_theta},
      {"ISE x", &RunMetrics::ise_x, &PaperColumn::ise_x},
      {"ISE θ_cog", &RunMetrics::ise_theta, &PaperColumn::ise_theta},
      {"MAE x", &RunMetrics::mae_x, &PaperColumn::mae_x},
      {"MAE θ_cog", &RunMetrics::mae_theta, &PaperColumn::mae_theta},
      {"ISCI", &RunMetrics::isci, &PaperColumn::isci},
  };
  for (const Row& row : rows) {
    md << "| " << row.label << " |";
    for (const StudyRun& r : runs) {
      md << " " << Num(r.result.metrics.*row.ours);
      if (const PaperColumn* p = PaperFor(r.name))
        md << " (paper " << Num(p->*row.paper) << ")";
      md << " |";
    }
    md << "\n";
  }
  md << "\n## Other figures of each run\n\n";
  md << "| | fell | peak \\|θ_cog\\| (deg) | peak \\|u\\| (N·m) | in saturation | "
        "settling "
        "(2 %) of the position steps | recovery after the payload step |\n";
  md << "|---|---|---|---|---|---|---|\n";
  for (const StudyRun& r : runs) {
    const RunMetrics& m = r.result.metrics;
    md << "| " << Label(r.name) << " | "
       << (m.fell ? "yes, at " + Num(m.fell_at.value_or(0.0)) + " s" : std::string("no"))
       << " | " << Num(m.peak_theta * 180.0 / std::numbers::pi) << " | " << Num(m.peak_u)
       << " | " << Num(100.0 * m.saturation_fraction) << " % | ";
    for (std::size_t i = 0; i < m.settling_s.size(); ++i) {
      md << (i ? ", " : "") << Opt(m.settling_s[i]);
    }
    md << " | " << Opt(m.payload_recovery_s) << " |\n";
  }
  md << "\nRecovery: time after the payload step until |e_x| ≤ 2 cm and |e_θ| ≤ 1° hold "
        "until the next reference change.\n";

  bool any_qp = false;
  for (const StudyRun& r : runs) any_qp = any_qp || r.result.metrics.qp_steps > 0;
  if (any_qp) {
    md << "\n## QP solves of the MPC controllers\n\n";
    md << "| | steps | status counts | fallbacks | samples on a clamped ρ | solve time "
          "median / p99 / max (µs) |\n";
    md << "|---|---|---|---|---|---|\n";
    for (const StudyRun& r : runs) {
      const RunMetrics& m = r.result.metrics;
      if (m.qp_steps == 0) continue;
      md << "| " << Label(r.name) << " | " << m.qp_steps << " | ";
      for (std::size_t i = 0; i < m.qp_status_counts.size(); ++i) {
        md << (i ? ", " : "") << m.qp_status_counts[i].first << " "
           << m.qp_status_counts[i].second;
      }
      md << " | " << m.fallbacks << " | " << m.rho_clamped_samples << " | "
         << Num(m.qp_time_median_us) << " / " << Num(m.qp_time_p99_us) << " / "
         << Num(m.qp_time_max_us) << " |\n";
    }
    md << "\nSolve times are wall-clock on the machine that ran the study (also in "
          "timing.json; metrics.json holds only deterministic figures).\n";
  }

  md << "\n## The paper's claims on this plant\n\n";
  md << "| claim | holds here? | measured |\n|---|---|---|\n";
  for (const OrderingCheck& c : CheckPaperOrderings(runs)) {
    md << "| " << c.claim << " | "
       << (!c.testable ? "not testable" : (c.holds ? "**yes**" : "**no**")) << " | "
       << c.observed << " |\n";
  }
  md << "\nThese are the toolkit's own measurements with the configured gains; a claim "
        "marked **no** does not hold on this plant with these settings.\n";

  if (!figures.empty()) {
    md << "\n## Figures\n\n";
    for (const std::string& f : figures) md << "![" << f << "](" << f << ")\n\n";
  }
  return md.str();
}

}  // namespace ampc
