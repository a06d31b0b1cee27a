#include "ampc/studies/report/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "ampc/common/csv.h"
#include "ampc/common/number_text.h"

namespace ampc {

namespace {

using Json = nlohmann::ordered_json;

// The paper's Tables 2, 4, 7 and 9 (docs/paper-study.md, "The paper's figures").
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

std::string Opt(const std::optional<double>& v, const char* unit = " s") {
  return v ? TableNumberText(*v) + unit : std::string("not reached");
}

Json OptJson(const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); }

// The fields of a controller in metrics.json, in order: what MetricsJson writes and, the
// scalar ones, the columns of per_seed.csv (one list, so the two cannot drift). `shown`:
// written only when it holds (null: always).
struct MetricField {
  const char* key;
  bool scalar;  // a number (or a bool, or a time that may be null): a per_seed.csv column
  Json (*value)(const RunMetrics&);
  bool (*shown)(const RunMetrics&) = nullptr;
};

bool HasQp(const RunMetrics& m) { return m.qp_steps > 0; }

bool Charged(const RunMetrics& m) { return m.compute_charged; }

const std::vector<MetricField>& MetricFields() {
  static const std::vector<MetricField> fields = {
      {"iae_x", true, [](const RunMetrics& m) { return Json(m.iae_x); }},
      {"ise_x", true, [](const RunMetrics& m) { return Json(m.ise_x); }},
      {"mae_x", true, [](const RunMetrics& m) { return Json(m.mae_x); }},
      {"iae_theta", true, [](const RunMetrics& m) { return Json(m.iae_theta); }},
      {"ise_theta", true, [](const RunMetrics& m) { return Json(m.ise_theta); }},
      {"mae_theta", true, [](const RunMetrics& m) { return Json(m.mae_theta); }},
      {"isci", true, [](const RunMetrics& m) { return Json(m.isci); }},
      {"fell", true, [](const RunMetrics& m) { return Json(m.fell); }},
      {"fell_at", true, [](const RunMetrics& m) { return OptJson(m.fell_at); }},
      {"diverged", true, [](const RunMetrics& m) { return Json(m.diverged); }},
      {"diverged_at", true, [](const RunMetrics& m) { return OptJson(m.diverged_at); }},
      {"divergence", false, [](const RunMetrics& m) { return Json(m.divergence); },
       [](const RunMetrics& m) { return m.diverged; }},
      {"peak_theta", true, [](const RunMetrics& m) { return Json(m.peak_theta); }},
      {"peak_theta_after_start", true,
       [](const RunMetrics& m) { return Json(m.peak_theta_after_start); }},
      {"peak_u", true, [](const RunMetrics& m) { return Json(m.peak_u); }},
      {"saturation_fraction", true,
       [](const RunMetrics& m) { return Json(m.saturation_fraction); }},
      {"settling_time_s", false,
       [](const RunMetrics& m) {
         Json settling = Json::array();
         for (const auto& t : m.settling_s) settling.push_back(OptJson(t));
         return settling;
       }},
      {"payload_recovery_s", true,
       [](const RunMetrics& m) { return OptJson(m.payload_recovery_s); }},
      {"payload_response", false,
       [](const RunMetrics& m) {
         Json payload = Json::array();
         for (const PayloadResponse& p : m.payload) {
           payload.push_back({{"t", p.t},
                              {"window_s", p.window_s},
                              {"peak_excursion_x", p.peak_excursion_x},
                              {"iae_x", p.iae_x},
                              {"iae_theta", p.iae_theta},
                              {"recovery_s", OptJson(p.recovery_s)}});
         }
         return payload;
       }},
      {"payload_peak_x", true,
       [](const RunMetrics& m) { return Json(m.payload_peak_x); }},
      {"payload_iae_x", true, [](const RunMetrics& m) { return Json(m.payload_iae_x); }},
      {"samples", true, [](const RunMetrics& m) { return Json(m.samples); }},
      {"qp_status_counts", false,
       [](const RunMetrics& m) {
         Json counts = Json::object();
         for (const auto& [status, n] : m.qp_status_counts) counts[status] = n;
         return counts;
       },
       HasQp},
      {"qp_fallbacks", true, [](const RunMetrics& m) { return Json(m.fallbacks); },
       HasQp},
      {"rho_clamped_samples", true,
       [](const RunMetrics& m) { return Json(m.rho_clamped_samples); }, HasQp},
      {"deadline_misses", true,
       [](const RunMetrics& m) { return Json(m.deadline_misses); }, Charged},
      {"compute_median_us", true,
       [](const RunMetrics& m) { return Json(m.compute_median_us); }, Charged},
      {"compute_p99_us", true, [](const RunMetrics& m) { return Json(m.compute_p99_us); },
       Charged},
      {"compute_max_us", true, [](const RunMetrics& m) { return Json(m.compute_max_us); },
       Charged},
      {"delay_median_us", true,
       [](const RunMetrics& m) { return Json(m.delay_median_us); }, Charged},
      {"delay_p99_us", true, [](const RunMetrics& m) { return Json(m.delay_p99_us); },
       Charged},
      {"delay_max_us", true, [](const RunMetrics& m) { return Json(m.delay_max_us); },
       Charged},
  };
  return fields;
}

// A scalar of metrics.json as a per_seed.csv cell: numbers as round-trip text, a bool
// as 1 or 0, null (a time never reached) as empty.
std::string CsvCell(const Json& v) {
  if (v.is_boolean()) return v.get<bool>() ? "1" : "0";
  if (v.is_number_float()) return RoundTripText(v.get<double>());
  if (v.is_number()) return v.dump();
  return "";
}

std::size_t Errors(const ControllerSamples& s) {
  std::size_t n = 0;
  for (const RunMetrics& m : s.runs) n += m.error.empty() ? 0 : 1;
  return n;
}

}  // namespace

std::vector<ControllerSamples> SamplesOf(const std::vector<StudyRun>& runs) {
  std::vector<ControllerSamples> s;
  for (const StudyRun& r : runs) s.push_back({r.name, {r.result.metrics}});
  return s;
}

std::string MetricDefinitions() {
  return "Definitions (where they depart from the paper's): the payload response is "
         "scored for every payload change by the peak |e_x| and the IAE of e_x and e_θ "
         "over a window of " +
         TableNumberText(kPayloadWindowS) +
         " s after it, cut at the next event (reference or payload change); the recovery "
         "time (until |e_x| ≤ 2 cm and |e_θ| ≤ 1° hold to the window's end) is kept only "
         "as a secondary figure, being a threshold that a run just inside the bands "
         "passes "
         "at once. A settling time is measured in the window from its reference step to "
         "the next event of any kind. The peak |θ_cog| is given over the whole run (it "
         "holds the initial tilt) and after the start (from the first event on). "
         "Claims: each comparison \"A below B\" is judged on the paired difference "
         "A − B against a margin of practical equivalence, a share of B's mean: holds "
         "or fails when its 95 % confidence interval lies beyond the margin on the "
         "claimed or the other side, equivalent when its 90 % interval lies inside it "
         "(two one-sided tests), inconclusive otherwise; a claim about a controller that "
         "fell, or one with a run that failed (threw an error), is not comparable.\n";
}

namespace {

// What the intervals over seeds cover, in words.
std::string UncertaintyCovers(const UncertaintySettings& u) {
  return u.plant.empty() ? "sensor noise only"
                         : "sensor noise and plant draws: " + PlantSpreadText(u.plant);
}

std::string UncertaintyMarkdown(const UncertaintySettings& u) {
  if (u.plant.empty()) {
    return "The intervals cover **sensor noise only**: every seed runs the nominal "
           "plant (section `uncertainty` draws the plant too).\n\n";
  }
  return "The intervals cover **" + UncertaintyCovers(u) +
         "** (relative, uniform, each list element on its own). Seed s draws the "
         "noise and the plant from s: every controller of a seed runs the same plant "
         "(paired); the controllers are designed on the nominal plant. The drawn values "
         "are in plant_draws.csv.\n\n";
}

Json UncertaintyJson(const UncertaintySettings& u) {
  Json spread = Json::object();
  for (const auto& [name, s] : u.plant) spread[name] = s;
  return Json{
      {"sensor_noise", true}, {"plant_spread", spread}, {"covers", UncertaintyCovers(u)}};
}

}  // namespace

std::string StatisticsMarkdown(const std::vector<ControllerSamples>& seeds,
                               const UncertaintySettings* uncertainty) {
  std::ostringstream md;
  const std::size_t n = seeds.empty() ? 0 : seeds.front().runs.size();
  const bool draws = uncertainty != nullptr && !uncertainty->plant.empty();
  md << "\n## Over " << n
     << (draws ? " seeds: sensor noise and plant draws" : " noise seeds") << "\n\n";
  if (uncertainty != nullptr) md << UncertaintyMarkdown(*uncertainty);
  const std::vector<std::string> failed = FailedRuns(seeds);
  // An interval needs two runs: with fewer, a metric shows its mean alone.
  bool any_single = false;
  for (const ControllerSamples& s : seeds) {
    any_single = any_single || s.runs.size() - Errors(s) < 2;
  }
  md << "Mean ± half-width of the 95 % confidence interval (Student t); falls "
        "counted"
     << (failed.empty() ? "" : "; runs that failed (below) left out and counted")
     << (any_single ? "; n = 1: no interval (the mean alone where fewer than 2 runs "
                      "completed)"
                    : "")
     << ".\n\n";
  md << "| | falls |" << (failed.empty() ? "" : " failed |")
     << " IAE x | ISE x | IAE θ_cog | ISCI | payload IAE_x | payload peak e_x |\n";
  md << "|---|---|" << (failed.empty() ? "" : "---|") << "---|---|---|---|---|---|\n";
  for (const ControllerSamples& s : seeds) {
    std::size_t falls = 0;
    for (const RunMetrics& m : s.runs) falls += m.fell ? 1 : 0;
    md << "| " << Label(s.name) << " | " << falls << " |";
    if (!failed.empty()) md << " " << Errors(s) << " |";
    for (double RunMetrics::*metric :
         {&RunMetrics::iae_x, &RunMetrics::ise_x, &RunMetrics::iae_theta,
          &RunMetrics::isci, &RunMetrics::payload_iae_x, &RunMetrics::payload_peak_x}) {
      const SampleStats st = ComputeStats(CompletedValues(s, metric));
      md << " " << TableNumberText(st.mean);
      if (st.n >= 2) md << " ± " << TableNumberText(st.ci_high - st.mean);
      md << " |";
    }
    md << "\n";
  }
  if (!failed.empty()) {
    md << "\n**" << failed.size()
       << " run(s) failed** (threw an error; no data point, not a fall):\n\n";
    for (const std::string& f : failed) md << "- " << f << "\n";
  }
  return md.str();
}

std::vector<std::string> FailedRuns(const std::vector<ControllerSamples>& samples) {
  std::vector<std::string> failed;
  for (const ControllerSamples& s : samples) {
    for (const RunMetrics& m : s.runs) {
      if (!m.error.empty()) failed.push_back(Label(s.name) + ", " + m.error);
    }
  }
  return failed;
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
    for (const MetricField& f : MetricFields()) {
      if (f.shown == nullptr || f.shown(m)) c[f.key] = f.value(m);
    }
    controllers[r.name] = c;
  }
  Json root;
  root["scenario"] = scenario;
  root["controllers"] = controllers;
  return root.dump(2) + "\n";
}

std::string StatisticsJson(const std::vector<std::uint64_t>& seeds,
                           const std::vector<ControllerSamples>& samples,
                           const UncertaintySettings* uncertainty) {
  struct Metric {
    const char* key;
    double RunMetrics::*member;
  };
  const Metric metrics[] = {
      {"iae_x", &RunMetrics::iae_x},
      {"ise_x", &RunMetrics::ise_x},
      {"mae_x", &RunMetrics::mae_x},
      {"iae_theta", &RunMetrics::iae_theta},
      {"ise_theta", &RunMetrics::ise_theta},
      {"mae_theta", &RunMetrics::mae_theta},
      {"isci", &RunMetrics::isci},
      {"payload_iae_x", &RunMetrics::payload_iae_x},
      {"payload_peak_x", &RunMetrics::payload_peak_x},
      {"peak_theta_after_start", &RunMetrics::peak_theta_after_start}};
  const auto stats_json = [](const SampleStats& s) {
    return Json{
        {"n", s.n}, {"mean", s.mean}, {"std", s.std}, {"ci95", {s.ci_low, s.ci_high}}};
  };
  Json controllers = Json::object();
  for (const ControllerSamples& s : samples) {
    Json c;
    std::size_t falls = 0;
    Json errors = Json::array();
    for (const RunMetrics& m : s.runs) {
      falls += m.fell ? 1 : 0;
      if (!m.error.empty()) errors.push_back(m.error);
    }
    c["falls"] = falls;
    c["errors"] = errors;
    for (const Metric& m : metrics)
      c[m.key] = stats_json(ComputeStats(CompletedValues(s, m.member)));
    controllers[s.name] = c;
  }
  Json paired = Json::object();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    for (std::size_t j = i + 1; j < samples.size(); ++j) {
      Json p;
      for (const Metric& m : {metrics[0], metrics[1], metrics[7], metrics[6]}) {
        Json d =
            stats_json(ComputeStats(PairedDifferences(samples[i], samples[j], m.member)));
        // The second's mean over the same seeds, and the mean difference in percent of
        // it (what the claims' margins are shares of).
        std::vector<double> second;
        for (std::size_t k = 0; k < samples[i].runs.size() && k < samples[j].runs.size();
             ++k) {
          if (samples[i].runs[k].error.empty() && samples[j].runs[k].error.empty())
            second.push_back(samples[j].runs[k].*m.member);
        }
        const SampleStats ref = ComputeStats(second);
        d["reference_mean"] = ref.mean;
        d["percent"] = ref.mean != 0.0
                           ? Json(100.0 * d["mean"].get<double>() / std::abs(ref.mean))
                           : Json(nullptr);
        p[m.key] = d;
      }
      paired[samples[i].name + " - " + samples[j].name] = p;
    }
  }
  Json root;
  root["seeds"] = seeds;
  if (uncertainty != nullptr) root["uncertainty"] = UncertaintyJson(*uncertainty);
  root["controllers"] = controllers;
  root["paired_differences"] = paired;
  return root.dump(2) + "\n";
}

std::string PerSeedCsv(const std::vector<std::uint64_t>& seeds,
                       const std::vector<ControllerSamples>& samples) {
  // The computation columns only for a study that charges it (per_seed.csv of other
  // studies as before).
  bool charged = false;
  for (const ControllerSamples& s : samples) {
    for (const RunMetrics& m : s.runs) charged = charged || m.compute_charged;
  }
  const auto column = [charged](const MetricField& f) {
    return f.scalar && (charged || f.shown != Charged);
  };
  std::vector<std::string> header = {"controller", "seed"};
  for (const MetricField& f : MetricFields()) {
    if (column(f)) header.emplace_back(f.key);
  }
  header.emplace_back("error");
  std::string csv = CsvLine(header) + "\n";
  for (const ControllerSamples& s : samples) {
    for (std::size_t k = 0; k < s.runs.size(); ++k) {
      const RunMetrics& m = s.runs[k];
      std::vector<std::string> row = {
          s.name, k < seeds.size() ? std::to_string(seeds[k]) : std::string()};
      for (const MetricField& f : MetricFields()) {
        if (!column(f)) continue;
        // A failed run has no data: empty cells, the message in `error`.
        const bool has = m.error.empty() && (f.shown == nullptr || f.shown(m));
        row.push_back(has ? CsvCell(f.value(m)) : std::string());
      }
      row.push_back(m.error);
      csv += CsvLine(row) + "\n";
    }
  }
  return csv;
}

std::string TimingJson(const std::vector<StudyRun>& runs) {
  Json root = Json::object();
  for (const StudyRun& r : runs) {
    Json c;
    c["wall_time_s"] = r.result.wall_time_s;
    c["step_time_median_us"] = r.result.metrics.step_wall_median_us;
    c["step_time_p99_us"] = r.result.metrics.step_wall_p99_us;
    c["step_time_max_us"] = r.result.metrics.step_wall_max_us;
    if (r.result.metrics.qp_steps > 0) {
      c["qp_time_median_us"] = r.result.metrics.qp_time_median_us;
      c["qp_time_p99_us"] = r.result.metrics.qp_time_p99_us;
      c["qp_time_max_us"] = r.result.metrics.qp_time_max_us;
    }
    root[r.name] = c;
  }
  return root.dump(2) + "\n";
}

std::string NoiseFreeEffortMarkdown(const std::vector<ControllerSamples>& noisy,
                                    const std::vector<StudyRun>& noise_free) {
  std::ostringstream md;
  const std::size_t n = noisy.empty() ? 0 : noisy.front().runs.size();
  md << "\n## Control effort without sensor noise\n\n";
  md << "Every controller run once more on the same scenario with the sensor noise off "
        "(σ_x = σ_θ = 0; metrics_noise_free.json). ISCI = Σu²·Ts counts the torque "
        "chatter the noise drives too; the share of ISCI that is noise is "
        "1 − noise-free / with noise. The effort claim is judged on the runs with noise "
        "(as configured).\n\n";
  md << "| | ISCI with noise ("
     << (n > 1 ? "mean over " + std::to_string(n) + " seeds" : std::string("one run"))
     << ") | ISCI without noise | share from the noise | IAE x with / without noise "
        "|\n";
  md << "|---|---|---|---|---|\n";
  for (const StudyRun& r : noise_free) {
    const ControllerSamples* s = nullptr;
    for (const ControllerSamples& c : noisy) {
      if (c.name == r.name) s = &c;
    }
    if (s == nullptr) continue;
    const RunMetrics& m = r.result.metrics;
    const double isci = ComputeStats(CompletedValues(*s, &RunMetrics::isci)).mean;
    const double iae = ComputeStats(CompletedValues(*s, &RunMetrics::iae_x)).mean;
    md << "| " << Label(r.name) << (m.fell ? " (fell without noise)" : "") << " | "
       << TableNumberText(isci) << " | " << TableNumberText(m.isci) << " | "
       << (isci > 0.0 ? TableNumberText(100.0 * (1.0 - m.isci / isci)) + " %"
                      : std::string("—"))
       << " | " << TableNumberText(iae) << " / " << TableNumberText(m.iae_x) << " |\n";
  }
  return md.str();
}

std::string ComputeMarkdown(const ComputeSettings& compute,
                            const std::vector<StudyRun>& runs) {
  std::ostringstream md;
  md << "\n## Computation in the loop\n\n";
  const auto three = [](double a, double b, double c) {
    return TableNumberText(a) + " / " + TableNumberText(b) + " / " + TableNumberText(c);
  };
  if (compute.mode == ComputeMode::kNone) {
    md << "Computation is not charged (`simulation.compute: none`): each move is applied "
          "at its own sample instant, as if the controller took no time. The wall time "
          "of each controller's step on the machine that ran the study (median / p99 / "
          "max, µs; also in timing.json):\n\n";
    md << "| | step wall time (µs) |\n|---|---|\n";
    for (const StudyRun& r : runs) {
      const RunMetrics& m = r.result.metrics;
      md << "| " << Label(r.name) << " | "
         << three(m.step_wall_median_us, m.step_wall_p99_us, m.step_wall_max_us)
         << " |\n";
    }
    return md.str();
  }
  if (compute.mode == ComputeMode::kModel) {
    md << "Computation is charged by a stated time per step (`simulation.compute: "
          "model`, `compute_time`): the same on every machine.";
  } else {
    md << "Computation is charged by the measured wall time of each step "
          "(`simulation.compute: measured`): **these results depend on the machine "
          "and its load**, and differ from run to run.";
  }
  md << " The move of the sample at t reaches the plant at t + d, d the step's time "
        "rounded up to the integrator's step; the torque applied before holds until "
        "then. A move with d ≥ Ts is late: it is dropped, the previous torque is held "
        "over the whole sample and a deadline miss is counted; the next sample starts "
        "on time. The trace's u is the torque at each sample's start (compute_us and "
        "delay_us beside it).\n\n";
  md << "| | charged time per step (µs): median / p99 / max | delay of the moves applied "
        "(µs): median / p99 / max | deadline misses | step wall time, measured (µs): "
        "median / p99 / max |\n";
  md << "|---|---|---|---|---|\n";
  for (const StudyRun& r : runs) {
    const RunMetrics& m = r.result.metrics;
    md << "| " << Label(r.name) << " | "
       << three(m.compute_median_us, m.compute_p99_us, m.compute_max_us) << " | "
       << (m.deadline_misses == m.samples
               ? std::string("none applied")
               : three(m.delay_median_us, m.delay_p99_us, m.delay_max_us))
       << " | " << m.deadline_misses << " of " << m.samples << " | "
       << three(m.step_wall_median_us, m.step_wall_p99_us, m.step_wall_max_us) << " |\n";
  }
  md << "\nThe measured wall times are of this machine and run";
  md << (compute.mode == ComputeMode::kModel
             ? " (timing.json), not charged; metrics.json holds the charged figures "
               "only.\n"
             : "; they are the charged times here.\n");
  return md.str();
}

std::string ReportMarkdown(const Scenario& s, const std::string& config_source,
                           const std::vector<StudyRun>& runs,
                           const std::vector<std::string>& figures,
                           const std::vector<ControllerSamples>* seeds,
                           const ClaimMargins& margins,
                           const std::vector<StudyRun>* noise_free,
                           const UncertaintySettings* uncertainty,
                           const ComputeSettings& compute) {
  std::ostringstream md;
  md << "# ampc study: the paper's comparison on the " << s.plant << " plant\n\n";
  md << "Scenario: " << TableNumberText(s.duration)
     << " s at Ts = " << TableNumberText(s.ts) << " s; position reference";
  for (const auto& [t, v] : s.reference.points)
    md << " (" << TableNumberText(t) << " s → " << TableNumberText(v) << " m)";
  md << "; payload";
  for (const auto& [t, v] : s.payload.points)
    md << " (" << TableNumberText(t) << " s → " << TableNumberText(v) << " kg)";
  md << "; sensor noise σ_x = " << TableNumberText(s.noise.sigma_x)
     << " m, σ_θ = " << TableNumberText(s.noise.sigma_theta) << " rad, seed "
     << s.noise.seed << "; |τ_w| ≤ " << TableNumberText(s.torque_limit)
     << " N·m. Configuration: "
     << (config_source.empty() ? std::string("built-in paper defaults") : config_source)
     << ".\n\n";
  md << "Metrics over the control samples (docs/paper-study.md, \"Metrics\"): "
        "IAE = Σ|e|·Ts, ISE = Σe²·Ts, MAE = mean |e|, ISCI = Σu²·Ts, with "
        "e_x = x_ref − x (m) and "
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
      md << " " << TableNumberText(r.result.metrics.*row.ours);
      if (const PaperColumn* p = PaperFor(r.name))
        md << " (paper " << TableNumberText(p->*row.paper) << ")";
      md << " |";
    }
    md << "\n";
  }
  md << "\n## Other figures of each run\n\n";
  md << "| | fell | peak \\|θ_cog\\| (deg): all / after the start | peak \\|u\\| (N·m) | "
        "in saturation | settling (2 %) of the position steps | payload changes: peak "
        "\\|e_x\\| (m) / IAE_x (m·s) / recovery |\n";
  md << "|---|---|---|---|---|---|---|\n";
  for (const StudyRun& r : runs) {
    const RunMetrics& m = r.result.metrics;
    md << "| " << Label(r.name) << " | "
       << (m.fell ? "yes, at " + TableNumberText(m.fell_at.value_or(0.0)) + " s"
                  : std::string("no"))
       << " | " << TableNumberText(m.peak_theta * 180.0 / std::numbers::pi) << " / "
       << TableNumberText(m.peak_theta_after_start * 180.0 / std::numbers::pi) << " | "
       << TableNumberText(m.peak_u) << " | "
       << TableNumberText(100.0 * m.saturation_fraction) << " % | ";
    for (std::size_t i = 0; i < m.settling_s.size(); ++i) {
      md << (i ? ", " : "") << Opt(m.settling_s[i]);
    }
    md << " | ";
    for (std::size_t i = 0; i < m.payload.size(); ++i) {
      const PayloadResponse& p = m.payload[i];
      md << (i ? "; " : "") << "at " << TableNumberText(p.t)
         << " s: " << TableNumberText(p.peak_excursion_x) << " / "
         << TableNumberText(p.iae_x) << " / " << Opt(p.recovery_s);
    }
    md << " |\n";
  }
  for (const StudyRun& r : runs) {
    const RunMetrics& m = r.result.metrics;
    if (!m.diverged) continue;
    md << "\n**" << Label(r.name) << ": the simulation diverged** and stopped at "
       << m.divergence << ". Its metrics cover the samples before.\n";
  }
  md << "\n" << MetricDefinitions() << "\n";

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
         << TableNumberText(m.qp_time_median_us) << " / "
         << TableNumberText(m.qp_time_p99_us) << " / "
         << TableNumberText(m.qp_time_max_us) << " |\n";
    }
    md << "\nSolve times are wall-clock on the machine that ran the study (also in "
          "timing.json; metrics.json holds only deterministic figures).\n";
  }

  md << ComputeMarkdown(compute, runs);

  bool any_estimate = false;
  for (const StudyRun& r : runs) {
    if (!RhoEstimateErrors(r.result.rows, kRhoEstimateSettleS).empty()) {
      any_estimate = true;
    }
  }
  if (any_estimate) {
    md << "\n## Estimated payload\n\n";
    md << "Controllers that schedule on their own estimate ρ̂ of ρ (not the told value), "
          "scored from "
       << TableNumberText(kRhoEstimateSettleS)
       << " s after the start and after each payload change to the next change: the "
          "largest and the mean |ρ̂ − ρ| / ρ, and the time from which the error stays "
          "within 10 % to the stretch's end.\n\n";
    md << "| | stretch (s) | true ρ (kg) | max error | mean error | within 10 % from "
          "(s) |\n";
    md << "|---|---|---|---|---|---|\n";
    for (const StudyRun& r : runs) {
      for (const RhoEstimateWindow& w :
           RhoEstimateErrors(r.result.rows, kRhoEstimateSettleS)) {
        md << "| " << Label(r.name) << " | " << TableNumberText(w.from) << "–"
           << TableNumberText(w.to) << " | " << TableNumberText(w.rho) << " | "
           << TableNumberText(100.0 * w.max_relative_error) << " % | "
           << TableNumberText(100.0 * w.mean_relative_error) << " % | "
           << Opt(w.within_10_percent_from, "") << " |\n";
      }
    }
  }

  if (seeds != nullptr) md << StatisticsMarkdown(*seeds, uncertainty);
  const std::vector<ControllerSamples> judged =
      seeds != nullptr ? *seeds : SamplesOf(runs);
  const std::vector<ClaimCheck> paper_claims =
      CheckPaperClaims(judged, margins, noise_free);
  md << "\n## The paper's claims on this plant\n\n";
  md << "Judged on the paper's four cascades. " << ClaimRulesText(margins) << "\n";
  md << ClaimsMarkdown(paper_claims);
  md << "\nThese are the toolkit's own measurements with the configured gains; a claim "
        "that **fails** does not hold on this plant with these settings.\n";
  const std::vector<ClaimCheck> beyond = CheckBeyondPaperClaims(judged, margins);
  if (!beyond.empty()) {
    md << "\n## Beyond the paper\n\n";
    md << "The toolkit's own claims, not the paper's: its extra baselines (the "
          "fixed-model MPC/LQG, and the estimated-payload AMPC where run), judged by the "
          "same rules and margins.\n\n";
    md << ClaimsMarkdown(beyond);
  }
  if (noise_free != nullptr && !noise_free->empty()) {
    md << NoiseFreeEffortMarkdown(judged, *noise_free);
  }

  if (!figures.empty()) {
    md << "\n## Figures\n\n";
    for (const std::string& f : figures) md << "![" << f << "](" << f << ")\n\n";
  }
  return md.str();
}

}  // namespace ampc
