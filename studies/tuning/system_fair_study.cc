#include "ampc/studies/tuning/system_fair_study.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "ampc/common/input_error.h"
#include "ampc/common/number_text.h"
#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/output_file.h"
#include "ampc/studies/engine/study_output.h"
#include "ampc/studies/sweeps/job_runner.h"
#include "ampc/studies/tuning/fair_report_internal.h"

namespace ampc {

namespace system_fair_internal {

using fair_internal::BoundsJson;
using fair_internal::Json;
using fair_internal::SeedsText;
using fair_internal::Sig;
using fair_internal::StatsJson;

std::string Interval(const SampleStats& s) {
  if (s.n == 0) return "—";
  if (s.n < 2) return Sig(s.mean) + " (n = 1)";
  return Sig(s.mean) + " [" + Sig(s.ci_low) + ", " + Sig(s.ci_high) + "]";
}

// The search as fair.json holds it (the keys scripts/plot_fair.py reads).
Json RestartsJson(const TuningRestarts& r) {
  Json list = Json::array();
  for (const AutotuneResult& a : r.restarts) {
    list.push_back({{"restart", a.restart},
                    {"hand_cost", a.hand_cost},
                    {"tuned_cost", a.tuned_cost},
                    {"evaluations", a.evaluations},
                    {"last_improvement", a.last_improvement},
                    {"at_bound", BoundsJson(a.at_bound)},
                    {"best_so_far", a.best_so_far}});
  }
  return Json{{"budget", r.restarts.empty() ? 0 : r.Best().budget},
              {"best_restart", r.best},
              {"spread", r.spread},
              {"converged", r.converged},
              {"restarts", list}};
}

// The searches of `names` (restarts each) in parallel, grouped per controller.
std::vector<TuningRestarts> TuneAll(
    const std::vector<SystemTuningConfig>& configs, const std::vector<std::string>& names,
    const std::vector<std::optional<ParameterSpace>>& spaces,
    const std::vector<std::filesystem::path>& logs, const FairStudyOptions& o) {
  const auto restarts = static_cast<std::size_t>(configs.front().tuning.restarts);
  std::vector<double> margins;
  for (const SystemTuningConfig& c : configs) margins.push_back(c.tuning.restart_margin);
  return fair_internal::TuneRestarts(names, restarts, spaces, logs, margins, {}, o,
                                     [&](std::size_t i, const AutotuneOptions& a) {
                                       return AutotuneSystem(configs[i], a);
                                     });
}

// The metrics of each (controller, seed) run of `sections` on `scenario`.
std::vector<std::vector<SystemMetrics>> Evaluate(
    const SystemTuningConfig& config, const std::vector<ControllerSettings>& sections,
    const SystemScenario& scenario, const std::vector<std::uint64_t>& seeds,
    int threads) {
  const std::size_t ns = seeds.size();
  const std::vector<SystemMetrics> flat =
      RunJobs<SystemMetrics>(sections.size() * ns, threads, [&](std::size_t j) {
        SystemScenario s = scenario;
        s.seed = seeds[j % ns];
        try {
          return RunSystemController(sections[j / ns], config.study, s).metrics;
        } catch (const std::exception& e) {
          SystemMetrics m;
          m.error = e.what();
          return m;
        }
      });
  std::vector<std::vector<SystemMetrics>> out(sections.size());
  for (std::size_t j = 0; j < flat.size(); ++j) out[j / ns].push_back(flat[j]);
  return out;
}

std::string VerdictWord(const PairComparison& c) {
  switch (c.verdict) {
    case Verdict::kHolds:
      return "lower";
    case Verdict::kFails:
      return "higher";
    case Verdict::kEquivalent:
      return "equivalent";
    case Verdict::kInconclusive:
      return "inconclusive";
    case Verdict::kNotComparable:
      return "not comparable (" + c.reason + ")";
  }
  return "";
}

std::string RankingMarkdown(const SystemRanking& r, double margin) {
  std::ostringstream md;
  md << "| rank | controller | J: mean [95 % CI] | failed / errors of runs | J − J(#1): "
        "mean [95 % CI] | in % of its J | #1 is |\n|---|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const SystemRankingRow& row = r.rows[i];
    md << "| " << i + 1 << " | " << ControllerLabel(row.name) << " | "
       << Interval(row.cost) << " | " << row.failures << " / " << row.errors << " of "
       << row.runs << " | ";
    if (!row.versus_first) {
      md << "— | — | — |\n";
      continue;
    }
    const PairComparison& c = *row.versus_first;
    if (c.verdict == Verdict::kNotComparable) {
      md << "— | — | " << VerdictWord(c) << " |\n";
      continue;
    }
    // ComparePair gives first − this one; the table shows this one − first.
    md << Sig(-c.difference);
    if (c.n >= 2) md << " [" << Sig(-c.ci95_high) << ", " << Sig(-c.ci95_low) << "]";
    md << " | " << (std::isfinite(c.percent) ? Sig(-c.percent) : std::string("—"))
       << " | " << VerdictWord(c) << " |\n";
  }
  md << "\n\"#1 is lower\": the paired difference's 95 % interval lies beyond the margin "
        "("
     << Sig(100.0 * margin)
     << " % of the other's mean J); \"equivalent\": its 90 % interval lies inside "
        "±margin; "
        "\"inconclusive\": neither. A controller with a failed or errored run is not "
        "compared (its runs are listed).\n";
  return md.str();
}

std::string ScenarioText(const SystemScenario& s) {
  std::ostringstream t;
  t << NumberText(s.duration) << " s at ts " << NumberText(s.ts) << " s; references: ";
  std::string refs;
  for (const auto& [name, sched] : s.references) {
    std::string pts;
    for (const auto& [time, v] : sched.points) {
      pts += (pts.empty() ? "" : ", ") + std::string("(") + NumberText(time) + " s, " +
             NumberText(v) + ")";
    }
    refs += (refs.empty() ? "" : "; ") + name + " " + pts;
  }
  t << (refs.empty() ? "equilibrium" : refs) << "; events: ";
  std::string ev;
  for (const ParameterEvent& e : s.events) {
    ev += (ev.empty() ? "" : ", ") + e.parameter + " = " + NumberText(e.value) + " at " +
          NumberText(e.t) + " s";
  }
  t << (ev.empty() ? "none" : ev);
  return t.str();
}

}  // namespace system_fair_internal

namespace sfi = system_fair_internal;

ControllerSamples SystemCostSamples(const std::string& name,
                                    const std::vector<SystemMetrics>& metrics,
                                    double duration, const TuningSettings& t) {
  ControllerSamples s;
  s.name = name;
  for (const SystemMetrics& m : metrics) {
    RunMetrics r;
    if (!m.error.empty()) {
      r.error = m.error;
    } else if (m.diverged) {
      r.error = "diverged: " + m.divergence;
    } else {
      r.iae_x = SystemScenarioCost(m, duration, t);
      r.fell = m.failed;
    }
    s.runs.push_back(r);
  }
  return s;
}

SystemRanking RankByCost(const std::vector<ControllerSamples>& samples,
                         const std::string& set, const std::string& scenario,
                         double margin) {
  SystemRanking r;
  r.set = set;
  r.scenario = scenario;
  for (const ControllerSamples& s : samples) {
    SystemRankingRow row;
    row.name = s.name;
    row.runs = s.runs.size();
    std::vector<double> j;
    for (const RunMetrics& m : s.runs) {
      if (!m.error.empty()) {
        ++row.errors;
        continue;
      }
      if (m.fell) ++row.failures;
      j.push_back(m.iae_x);
    }
    row.cost = ComputeStats(j);
    r.rows.push_back(row);
  }
  std::stable_sort(r.rows.begin(), r.rows.end(),
                   [](const SystemRankingRow& a, const SystemRankingRow& b) {
                     const std::size_t fa = a.failures + a.errors,
                                       fb = b.failures + b.errors;
                     if (fa != fb) return fa < fb;
                     return a.cost.mean < b.cost.mean;
                   });
  ClaimMargins margins;
  margins.iae_x = margin;
  for (std::size_t i = 1; i < r.rows.size(); ++i) {
    r.rows[i].versus_first =
        ComparePair(samples, r.rows[0].name, r.rows[i].name, ClaimMetric::kIaeX, margins);
  }
  return r;
}

SystemFairResult RunSystemFairStudy(const SystemTuningConfig& config,
                                    const FairStudyOptions& o) {
  namespace fs = std::filesystem;
  using sfi::Json;
  const fs::path tuned_dir = o.out_dir / "tuned";
  fair_internal::CheckFreshOutput(o);
  if (o.check_budget) {
    throw InputError("", "--check-budget", "is not supported on any plant yet");
  }
  const TuningSettings& t = config.tuning;
  // Every input checked before minutes of work.
  fair_internal::CheckDisjointSeeds(t.seeds, t.evaluation_seeds, o.seeds_field,
                                    config.source);
  if (config.held_out) {
    fair_internal::CheckDisjointSeeds(t.seeds, config.held_out_seeds,
                                      o.held_out_seeds_field, config.source);
  }
  std::vector<std::string> names;
  std::vector<ControllerSettings> hand;
  for (const ControllerSettings& s : config.study.controllers) {
    if (!s.definition().build_system) {
      throw InputError(config.source, "controllers",
                       "'" + s.name() + "' has no any-plant form (build_system)");
    }
    CheckTuningBudget(t, s.name(), s.definition().parameter_space().size(),
                      o.budget_field);
    names.push_back(s.name());
    hand.push_back(s);
  }
  fs::create_directories(tuned_dir);

  SystemFairResult r;
  const std::size_t n = names.size();
  std::vector<fs::path> logs;
  for (const std::string& name : names) {
    logs.push_back(tuned_dir / (name + ".yaml.evaluations.csv"));
  }
  const std::vector<TuningRestarts> first =
      sfi::TuneAll(std::vector<SystemTuningConfig>(n, config), names,
                   std::vector<std::optional<ParameterSpace>>(n), logs, o);
  for (std::size_t i = 0; i < n; ++i) {
    r.controllers.push_back(SystemFairController{
        names[i], first[i].Best(), first[i], std::nullopt, {}, {}, {}, {}});
  }
  if (t.widen > 1.0) {  // parameters at a bound: again in a widened box, from the best
    const auto widened = fair_internal::WidenedSearches<SystemTuningConfig>(
        names, first, t.widen, tuned_dir,
        [&](std::size_t i, const AutotuneResult& best) {
          SystemTuningConfig c = config;
          for (ControllerSettings& s : c.study.controllers) {
            if (s.name() == names[i]) s = best.tuned;
          }
          return c;
        },
        [&](const auto& configs, const auto& wnames, const auto& spaces,
            const auto& wlogs) {
          return sfi::TuneAll(configs, wnames, spaces, wlogs, o);
        });
    for (std::size_t i = 0; i < n; ++i) {
      if (!widened[i]) continue;
      SystemFairController& c = r.controllers[i];
      c.widened = widened[i];
      fair_internal::KeepBetterWidened(c.tuning, *widened[i]);
    }
  }
  std::vector<ControllerSettings> tuned;
  for (const SystemFairController& c : r.controllers) {
    tuned.push_back(c.tuning.tuned);
    WriteFileAtomically(tuned_dir / (c.name + ".yaml"), [&](std::ostream& out) {
      out << TunedSystemConfigYaml(config, c.tuning);
    });
  }

  // Evaluation: hand-tuned and tuned sets over the evaluation seeds.
  const SystemScenario& scenario = config.study.scenario;
  const auto eh = sfi::Evaluate(config, hand, scenario, t.evaluation_seeds, o.threads);
  const auto et = sfi::Evaluate(config, tuned, scenario, t.evaluation_seeds, o.threads);
  for (std::size_t i = 0; i < n; ++i) {
    r.controllers[i].hand = eh[i];
    r.controllers[i].tuned = et[i];
  }
  const auto samples = [&](bool tuned_set, bool held) {
    std::vector<ControllerSamples> s;
    const double duration = held ? config.held_out->duration : scenario.duration;
    for (const SystemFairController& c : r.controllers) {
      const std::vector<SystemMetrics>& m =
          held ? (tuned_set ? c.tuned_held_out : c.hand_held_out)
               : (tuned_set ? c.tuned : c.hand);
      s.push_back(SystemCostSamples(c.name, m, duration, t));
    }
    return s;
  };
  r.rankings.push_back(
      RankByCost(samples(true, false), "tuned", "tuning", config.margin));
  r.rankings.push_back(
      RankByCost(samples(false, false), "hand", "tuning", config.margin));
  if (config.held_out) {
    const auto hh =
        sfi::Evaluate(config, hand, *config.held_out, config.held_out_seeds, o.threads);
    const auto th =
        sfi::Evaluate(config, tuned, *config.held_out, config.held_out_seeds, o.threads);
    for (std::size_t i = 0; i < n; ++i) {
      r.controllers[i].hand_held_out = hh[i];
      r.controllers[i].tuned_held_out = th[i];
    }
    r.rankings.push_back(
        RankByCost(samples(true, true), "tuned", "held_out", config.margin));
    r.rankings.push_back(
        RankByCost(samples(false, true), "hand", "held_out", config.margin));
  }

  // fair.json: the searches (as the robot's fair.json holds them) and the rankings.
  Json controllers = Json::object();
  for (const SystemFairController& c : r.controllers) {
    controllers[c.name] = {
        {"parameters", c.tuning.parameters.size()},
        {"tuning", fair_internal::TuningJson(c.tuning)},
        {"search", sfi::RestartsJson(c.restarts)},
        {"widened", c.widened ? sfi::RestartsJson(*c.widened) : Json(nullptr)},
        {"converged", c.Final().converged},
        {"at_bound", sfi::BoundsJson(c.tuning.at_bound)}};
  }
  Json rankings = Json::array();
  for (const SystemRanking& k : r.rankings) {
    Json rows = Json::array();
    for (const SystemRankingRow& row : k.rows) {
      Json j = {{"controller", row.name},
                {"cost", sfi::StatsJson(row.cost)},
                {"runs", row.runs},
                {"failures", row.failures},
                {"errors", row.errors}};
      if (row.versus_first) {
        const PairComparison& c = *row.versus_first;
        j["versus_first"] = {
            {"verdict", sfi::VerdictWord(c)},
            {"n", c.n},
            {"difference", -c.difference},
            {"ci95", {-c.ci95_high, -c.ci95_low}},
            {"percent", std::isfinite(c.percent) ? Json(-c.percent) : Json(nullptr)}};
      }
      rows.push_back(j);
    }
    rankings.push_back({{"set", k.set}, {"scenario", k.scenario}, {"rows", rows}});
  }
  Json root;
  root["plant"] = config.study.plant_name;
  root["cost"] = "J = iae_total + " + NumberText(t.w_u) + "·ISCI (+ " +
                 NumberText(t.fall_penalty) + "·(2 − t_f/T) on a failure)";
  root["cost_label"] = "best-so-far J (iae_total + w_u·ISCI)";
  root["seeds"] = t.evaluation_seeds;
  root["held_out_seeds"] = config.held_out ? Json(config.held_out_seeds) : Json::array();
  root["tuning"] = {{"budget", t.budget},
                    {"budget_per_parameter", t.budget_per_parameter},
                    {"restarts", t.restarts},
                    {"restart_margin", t.restart_margin},
                    {"global", t.global},
                    {"local", t.local},
                    {"global_share", t.global_share},
                    {"seeds", t.seeds}};
  root["margin"] = config.margin;
  root["cascades"] = controllers;
  root["rankings"] = rankings;
  WriteFileAtomically(o.out_dir / "fair.json",
                      [&](std::ostream& out) { out << root.dump(2) << "\n"; });
  WriteFileAtomically(o.out_dir / "config.yaml",
                      [&](std::ostream& out) { out << config.study_yaml << "\n"; });
  std::vector<std::string> figures;
  if (o.figures) {
    std::vector<std::string> args = {o.out_dir.string()};
    for (const std::string& name : names)
      args.push_back(name + "=" + ControllerLabel(name));
    for (const std::string& line : RunFigureScript("plot_fair.py", args)) {
      figures.push_back(fs::relative(line, o.out_dir).string());
    }
  }

  std::ostringstream md;
  md << "# Fair study on " << config.study.plant_name << "\n\n"
     << "Every controller tuned with the same rule (budget "
     << (t.budget_per_parameter > 0
             ? std::to_string(t.budget_per_parameter) + " evaluations per parameter"
             : std::to_string(t.budget) + " evaluations")
     << ", " << t.restarts << " restart(s), " << t.global << " then " << t.local
     << ") against J = iae_total + " << NumberText(t.w_u)
     << "·ISCI (+ a failure penalty), " << t.robust << " over the tuning seeds "
     << sfi::SeedsText(t.seeds) << "; then evaluated over the seeds "
     << sfi::SeedsText(t.evaluation_seeds) << ". The paper's claims concern the robot "
     << "and are not judged here: the controllers are ranked by J.\n\n"
     << "Tuning scenario: " << sfi::ScenarioText(scenario) << ".\n";
  if (config.held_out) {
    md << "Held-out scenario (seeds " << sfi::SeedsText(config.held_out_seeds)
       << "): " << sfi::ScenarioText(*config.held_out) << ".\n";
  }
  md << "\n## Tuning\n\n| controller | parameters | J hand → tuned (tuning seeds) | "
        "best at | restarts spread | at a bound |\n|---|---|---|---|---|---|\n";
  for (const SystemFairController& c : r.controllers) {
    std::string bounds;
    for (const BoundHit& h : c.tuning.at_bound) {
      bounds += (bounds.empty() ? "" : ", ") + std::string("`") + h.name + "` " +
                (h.upper ? "upper" : "lower");
    }
    md << "| " << ControllerLabel(c.name) << " | " << c.tuning.parameters.size() << " | "
       << sfi::Sig(c.tuning.hand_cost) << " → " << sfi::Sig(c.tuning.tuned_cost) << " | "
       << c.tuning.last_improvement << " of " << c.tuning.evaluations << " | "
       << sfi::Sig(100.0 * c.Final().spread) << " %"
       << (c.Final().converged ? "" : " (**not converged**)") << " | "
       << (bounds.empty() ? "none" : bounds) << " |\n";
  }
  for (const SystemRanking& k : r.rankings) {
    md << "\n## Ranking: " << (k.set == "tuned" ? "autotuned" : "hand-tuned") << ", "
       << (k.scenario == "tuning" ? "tuning scenario" : "held-out scenario") << "\n\n"
       << sfi::RankingMarkdown(k, config.margin);
  }
  for (const std::string& f : figures) md << "\n![tuning curves](" << f << ")\n";
  md << "\nThe tuned configurations are in tuned/NAME.yaml (each loads with `ampc study "
        "run --config`), every evaluation of the search in "
        "tuned/NAME.yaml.evaluations.csv; the numbers of this report in fair.json.\n";
  WriteFileAtomically(o.out_dir / "report.md",
                      [&](std::ostream& out) { out << md.str(); });
  return r;
}

}  // namespace ampc
