#include "ampc/studies/tuning/fair_study.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "ampc/common/input_error.h"
#include "ampc/common/number_text.h"
#include "ampc/studies/engine/output_file.h"
#include "ampc/studies/engine/study_engine.h"
#include "ampc/studies/engine/study_output.h"
#include "ampc/studies/sweeps/job_runner.h"
#include "ampc/studies/tuning/fair_report_internal.h"

namespace ampc {

Scenario HeldOutScenario() { return HeldOutScenarioOf(StudyConfig{}); }

void CheckFairSeeds(const StudyConfig& config, const std::string& seeds_field,
                    const std::string& held_out_field) {
  fair_internal::CheckDisjointSeeds(config.tuning.seeds, config.tuning.evaluation_seeds,
                                    seeds_field, config.source);
  fair_internal::CheckDisjointSeeds(config.tuning.seeds, config.held_out.seeds,
                                    held_out_field, config.source);
}

ControllerSettings WithSharedFields(ControllerSettings target,
                                    const ControllerSettings& source) {
  for (const SettingSpec& f : target.definition().settings) {
    const auto& from = source.definition().settings;
    const auto it = std::find_if(from.begin(), from.end(), [&](const SettingSpec& g) {
      return g.key == f.key && g.kind == f.kind;
    });
    if (it == from.end()) continue;
    switch (f.kind) {
      case SettingKind::kNumber:
      case SettingKind::kInteger:
        target.SetNumber(f.key, source.Number(f.key));
        break;
      case SettingKind::kFlag:
        target.SetFlag(f.key, source.Flag(f.key));
        break;
      case SettingKind::kText:
        target.SetText(f.key, source.Text(f.key));
        break;
      case SettingKind::kNumbers:
        target.SetNumbers(f.key, source.Numbers(f.key));
        break;
    }
  }
  return target;
}

// The one place that judges the adaptation claim on a pair of samples: a paired claim on
// payload IAE_x against its margin of practical equivalence.
ClaimCheck JudgeAdaptation(const ControllerSamples& ampc, const ControllerSamples& mpc,
                           const ClaimMargins& margins) {
  ControllerSamples a = ampc, m = mpc;
  a.name = "ampc_lqg";
  m.name = "mpc_lqg";
  return JudgeClaim(
      {a, m},
      "adaptation pays: AMPC/LQG below the fixed-model MPC/LQG in IAE_x over "
      "the payload windows, under the same parameters",
      {{"ampc_lqg", "mpc_lqg"}}, ClaimMetric::kPayloadIaeX, margins);
}

namespace {

using fair_internal::BoundsJson;
using fair_internal::Json;
using fair_internal::SeedsText;
using fair_internal::Sig;
using fair_internal::StatsJson;

std::vector<double> Costs(const ControllerSamples& s, const Scenario& scenario,
                          const TuningSettings& t) {
  std::vector<double> c;
  for (const RunMetrics& m : s.runs) {
    if (m.error.empty()) c.push_back(ScenarioCost(m, scenario.duration, t));  // no data
  }
  return c;
}

// a − b seed by seed over the seeds both completed.
SampleStats Paired(const ControllerSamples& a, const ControllerSamples& b,
                   const std::function<double(const RunMetrics&)>& value) {
  std::vector<double> d;
  for (std::size_t i = 0; i < a.runs.size() && i < b.runs.size(); ++i) {
    if (a.runs[i].error.empty() && b.runs[i].error.empty()) {
      d.push_back(value(a.runs[i]) - value(b.runs[i]));
    }
  }
  return ComputeStats(d);
}

Json ClaimsJson(const std::vector<ClaimCheck>& checks) {
  Json a = Json::array();
  for (const ClaimCheck& c : checks) {
    a.push_back(
        {{"claim", c.claim}, {"verdict", ToString(c.verdict)}, {"observed", c.observed}});
  }
  return a;
}

Json SchedulePoints(const HeldSchedule& h) {
  Json a = Json::array();
  for (const auto& [t, v] : h.points) a.push_back({t, v});
  return a;
}

Json ScenarioJson(const Scenario& s, const std::vector<std::uint64_t>& seeds) {
  return Json{
      {"duration", s.duration},
      {"ts", s.ts},
      {"plant", s.plant},
      {"initial_deg", s.initial_deg},
      {"reference", SchedulePoints(s.reference)},
      {"payload", SchedulePoints(s.payload)},
      {"noise", {{"sigma_x", s.noise.sigma_x}, {"sigma_theta", s.noise.sigma_theta}}},
      {"torque_limit", s.torque_limit},
      {"seeds", seeds}};
}

// Whether a restart found its best in the last 5 % of its budget: the cost was still
// falling when the budget ran out.
bool StillImproving(const TuningRestarts& r) {
  for (const AutotuneResult& a : r.restarts) {
    if (a.evaluations > 0 && a.last_improvement > 0.95 * a.evaluations) return true;
  }
  return false;
}

Json RestartsJson(const TuningRestarts& r) {
  Json list = Json::array();
  for (const AutotuneResult& a : r.restarts) {
    list.push_back({{"restart", a.restart},
                    {"tuned_cost", a.tuned_cost},
                    {"evaluations", a.evaluations},
                    {"last_improvement", a.last_improvement},
                    {"at_bound", BoundsJson(a.at_bound)},
                    {"best_so_far", a.best_so_far}});
  }
  Json box = Json::array();
  if (!r.restarts.empty()) {
    for (const Parameter& p : r.Best().space.parameters()) {
      box.push_back({{"parameter", p.name}, {"lower", p.lower}, {"upper", p.upper}});
    }
  }
  return Json{
      {"budget", r.restarts.empty() ? 0 : r.Best().budget},
      {"best_restart", r.best},
      {"spread", r.spread},
      {"converged", r.converged},
      {"still_improving", StillImproving(r)},
      {"at_bound", r.restarts.empty() ? Json::array() : BoundsJson(r.Best().at_bound)},
      {"box", box},
      {"restarts", list}};
}

// Rounded to 3 decimals, for tables.
std::string Short(double v) { return NumberText(std::round(v * 1000.0) / 1000.0); }

std::string Mean(const SampleStats& s) {
  if (s.n < 2) return Short(s.mean);
  return Short(s.mean) + " ± " + Short(s.ci_high - s.mean);
}

std::string Interval(const SampleStats& s) {
  if (s.n < 2) return Sig(s.mean) + " (n = " + std::to_string(s.n) + ": no interval)";
  return Sig(s.mean) + " [" + Sig(s.ci_low) + ", " + Sig(s.ci_high) + "]";
}

std::string Pairs(const HeldSchedule& h) {
  std::string t;
  for (const auto& [time, v] : h.points) {
    t += (t.empty() ? "" : ", ") + std::string("(") + NumberText(time) + " s, " +
         NumberText(v) + ")";
  }
  return t;
}

std::string BoundsText(const std::vector<BoundHit>& hits) {
  if (hits.empty()) return "none";
  std::string t;
  for (const BoundHit& h : hits) {
    t += (t.empty() ? "" : ", ") + std::string("`") + h.name + "` = " + Sig(h.value) +
         " at its " + (h.upper ? "upper" : "lower") + " bound " + Sig(h.bound);
  }
  return t;
}

std::string RestartCosts(const TuningRestarts& r) {
  std::string t;
  for (const AutotuneResult& a : r.restarts) {
    t += (t.empty() ? "" : " / ") + Short(a.tuned_cost) + " (best at " +
         std::to_string(a.last_improvement) + " of " + std::to_string(a.evaluations) +
         ")";
  }
  return t;
}

std::string ScenarioTable(const Scenario& tuning, const std::vector<std::uint64_t>& seeds,
                          const Scenario& held,
                          const std::vector<std::uint64_t>& held_seeds) {
  std::ostringstream md;
  md << "| field | tuning scenario (evaluation) | held-out scenario |\n|---|---|---|\n";
  md << "| duration | " << NumberText(tuning.duration) << " s | "
     << NumberText(held.duration) << " s |\n";
  md << "| ts | " << NumberText(tuning.ts) << " s | " << NumberText(held.ts) << " s |\n";
  md << "| plant | " << tuning.plant << " | " << held.plant << " |\n";
  md << "| initial_deg | " << NumberListText(tuning.initial_deg) << " ° | "
     << NumberListText(held.initial_deg) << " ° |\n";
  md << "| reference (t, x_ref m) | " << Pairs(tuning.reference) << " | "
     << Pairs(held.reference) << " |\n";
  md << "| payload (t, kg) | " << Pairs(tuning.payload) << " | " << Pairs(held.payload)
     << " |\n";
  md << "| noise σ_x, σ_θ | " << NumberText(tuning.noise.sigma_x) << " m, "
     << NumberText(tuning.noise.sigma_theta) << " rad | "
     << NumberText(held.noise.sigma_x) << " m, " << NumberText(held.noise.sigma_theta)
     << " rad |\n";
  md << "| torque_limit | " << NumberText(tuning.torque_limit) << " N·m | "
     << NumberText(held.torque_limit) << " N·m |\n";
  md << "| noise seeds | " << SeedsText(seeds) << " | " << SeedsText(held_seeds)
     << " |\n";
  return md.str();
}

std::string ReportOf(const StudyConfig& config, const FairStudyResult& r,
                     const std::vector<std::string>& figures) {
  const TuningSettings& t = config.tuning;
  std::ostringstream md;
  md << "# ampc study fair: every cascade tuned the same way\n\n";
  md << "Each cascade's registered parameters (inner and outer loops) were tuned by "
        "`ampc autotune` with the same rule: ";
  if (t.budget_per_parameter > 0) {
    md << t.budget_per_parameter << " evaluations per tuned parameter";
  } else {
    md << "a budget of " << t.budget << " evaluations";
  }
  md << " in each of " << t.restarts << " independent restart(s) (" << t.global
     << ", then " << t.local
     << "; restart 0 from the hand-tuned point, restart k ≥ 1 without it, "
        "the global stage randomized with seed tuning.seed + k), on the "
     << t.plant << " plant, the same cost J = IAE_x + " << NumberText(t.w_theta)
     << "·IAE_θ + " << NumberText(t.w_u) << "·ISCI (+ a fall penalty "
     << NumberText(t.fall_penalty) << "·(2 − t_fall/T)), in m·s, " << t.robust
     << " over noise seed(s) " << SeedsText(t.seeds)
     << ". The best restart's set is used. Hand-tuned and tuned sets are then evaluated "
        "on the full plant over noise seeds disjoint from the tuning ones, on the tuning "
        "scenario and on a held-out scenario that the tuning never saw (below, whole). "
        "Mean ± half-width of the 95 % confidence interval.\n\n";
  md << "| cascade | J tuning plant: hand → tuned | J tuning scenario: hand | tuned | J "
        "held out: hand | tuned |\n|---|---|---|---|---|---|\n";
  for (const FairCascade& c : r.cascades) {
    md << "| " << ControllerLabel(c.name) << " | " << Short(c.tuning.hand_cost) << " → "
       << Short(c.tuning.tuned_cost) << " | " << Mean(c.hand_cost) << " | "
       << Mean(c.tuned_cost) << " | " << Mean(c.hand_held_out) << " | "
       << Mean(c.tuned_held_out) << " |\n";
  }

  md << "\n## Did the tuning converge?\n\n"
     << "Per cascade: the budget of each restart, the tuned cost J of each restart (m·s) "
        "with the evaluation that found it (the last improvement), their spread "
        "(max − min)/min, and the parameters of the best set within "
     << NumberText(t.bound_tolerance * 100.0)
     << " % of the search box of a bound. A search that found its best in the last 5 % "
        "of "
        "its budget is marked (still improving): the restarts' agreement does not show "
        "that a larger budget would not find a lower cost (`--check-budget` runs the "
        "study at 2B). Restarts that disagree by more than "
     << NumberText(t.restart_margin * 100.0)
     << " % mark the cascade **not converged**: its tuned set, and every claim about it, "
        "depends on the search.\n\n";
  md << "| cascade | parameters | budget | J per restart (best at evaluation) | spread | "
        "converged | at a search bound |\n|---|---|---|---|---|---|---|\n";
  std::vector<std::string> unconverged;
  for (const FairCascade& c : r.cascades) {
    const auto row = [&](const TuningRestarts& rs, const std::string& label) {
      md << "| " << label << " | " << rs.Best().parameters.size() << " | "
         << rs.Best().budget << " | " << RestartCosts(rs) << " | "
         << Sig(rs.spread * 100.0) << " % | "
         << (rs.converged ? "yes" : "**not converged**")
         << (StillImproving(rs) ? " (still improving)" : "") << " | "
         << BoundsText(rs.Best().at_bound) << " |\n";
    };
    row(c.restarts, ControllerLabel(c.name));
    if (c.widened)
      row(*c.widened,
          ControllerLabel(c.name) + " (box widened ×" + NumberText(t.widen) + ")");
    if (!c.Final().converged) unconverged.push_back(ControllerLabel(c.name));
  }
  if (t.widen <= 1.0) {
    md << "\nParameters at a bound may want a wider box: rerun with `--widen-at-bound "
          "FACTOR` (tuning.widen) to re-tune those cascades in a box widened on those "
          "sides.\n";
  }
  if (!figures.empty()) {
    md << "\nBest-so-far cost of every restart against the evaluations:\n\n";
    for (const std::string& f : figures) md << "![" << f << "](" << f << ")\n";
  }

  md << "\n## The held-out scenario\n\n"
     << "Derived from the configuration's scenario unless its `held_out:` section sets a "
        "field (docs/file-formats.md); written out whole in config.yaml (the "
        "configuration "
        "this study ran) and in tuned/NAME.yaml.\n\n"
     << ScenarioTable(config.scenario, t.evaluation_seeds, r.held_out,
                      config.held_out.seeds);

  md << "\n## The paper's claims, hand-tuned\n\nTuning scenario:\n\n"
     << ClaimsMarkdown(r.hand_claims) << "\nHeld-out scenario:\n\n"
     << ClaimsMarkdown(r.hand_claims_held_out);
  md << "\n## The paper's claims, every cascade autotuned\n\n";
  if (!unconverged.empty()) {
    md << "**Not converged** (restarts disagree beyond the margin): ";
    for (std::size_t i = 0; i < unconverged.size(); ++i)
      md << (i ? ", " : "") << unconverged[i];
    md << ". A verdict below that concerns them is not settled by this tuning.\n\n";
  }
  md << "Tuning scenario:\n\n"
     << ClaimsMarkdown(r.tuned_claims) << "\nHeld-out scenario:\n\n"
     << ClaimsMarkdown(r.tuned_claims_held_out);
  md << "\n## Beyond the paper\n\nThe toolkit's own claims (its extra baselines), by "
        "the same rules and margins. Hand-tuned, tuning scenario:\n\n"
     << ClaimsMarkdown(r.hand_beyond) << "\nHand-tuned, held-out scenario:\n\n"
     << ClaimsMarkdown(r.hand_beyond_held_out) << "\nAutotuned, tuning scenario:\n\n"
     << ClaimsMarkdown(r.tuned_beyond) << "\nAutotuned, held-out scenario:\n\n"
     << ClaimsMarkdown(r.tuned_beyond_held_out);

  if (!r.cross_tuned.empty()) {
    md << "\n## Adaptation under the same parameters\n\n"
          "AMPC/LQG and the fixed-model MPC/LQG tuned separately differ in more than the "
          "adaptation (horizons, weights, noise model). Here both run with the same "
          "tuned parameters (every field the two sections share), once with AMPC/LQG's "
          "and once with MPC/LQG's, paired by noise seed: AMPC − MPC, mean and 95 % "
          "interval, and in percent of MPC/LQG's payload IAE_x (negative: adaptation "
          "helps).\n\n"
          "| parameters of | scenario | payload IAE_x AMPC − MPC (m·s) | J AMPC − MPC "
          "(m·s) | verdict | measured |\n|---|---|---|---|---|---|\n";
    for (const CrossTunedComparison& x : r.cross_tuned) {
      md << "| " << ControllerLabel(x.parameters) << " | " << x.scenario << " | "
         << Interval(x.payload_iae_x) << " (" << Sig(x.payload_iae_x_percent) << " %) | "
         << Interval(x.cost) << " | **" << ToString(x.claim.verdict) << "** | "
         << x.claim.observed << " |\n";
    }
  }
  if (!r.budget_check.empty()) {
    std::size_t changed = 0;
    for (const BudgetCheck& b : r.budget_check) changed += b.same() ? 0 : 1;
    md << "\n## Verdicts at budgets B and 2B\n\n"
       << "The whole study run again with twice the budget (budget_2x/): "
       << (changed == 0 ? std::string("every verdict of the tuned sets is the same.")
                        : std::to_string(changed) +
                              " verdict(s) change and are **not converged**: the "
                              "tuning, not the controllers, decides them.")
       << "\n\n| scenario | claim | at B | at 2B | |\n|---|---|---|---|---|\n";
    for (const BudgetCheck& b : r.budget_check) {
      md << "| " << b.where << " | " << b.claim << " | " << ToString(b.at_b) << " | "
         << ToString(b.at_2b) << " | " << (b.same() ? "same" : "**not converged**")
         << " |\n";
    }
  }
  md << "\n## Over seeds, tuning scenario: hand-tuned\n" << StatisticsMarkdown(r.hand);
  md << "\n## Over seeds, tuning scenario: autotuned\n" << StatisticsMarkdown(r.tuned);
  md << "\n## Over seeds, held-out scenario: hand-tuned\n"
     << StatisticsMarkdown(r.hand_held_out);
  md << "\n## Over seeds, held-out scenario: autotuned\n"
     << StatisticsMarkdown(r.tuned_held_out);
  md << "\n" << MetricDefinitions();
  md << "\nThe tuned configurations are in tuned/NAME.yaml (each loads with `ampc study "
        "paper --config`), every evaluation of the search in "
        "tuned/NAME.yaml.evaluations.csv (restart k ≥ 1: "
        "tuned/NAME.yaml.evaluations.restartK.csv); the numbers of this report in "
        "fair.json.\n";
  return md.str();
}

// The searches of `names` (restarts each) in parallel, grouped per controller.
std::vector<TuningRestarts> TuneAll(
    const std::vector<StudyConfig>& configs, const std::vector<std::string>& names,
    const std::vector<std::optional<ParameterSpace>>& spaces,
    const std::vector<std::filesystem::path>& logs, const FairStudyOptions& o) {
  const std::size_t restarts = static_cast<std::size_t>(configs.front().tuning.restarts);
  // The longest searches first (most parameters), so that the threads end together; the
  // results do not depend on the order.
  std::vector<std::size_t> order(names.size() * restarts), size(names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    size[i] = spaces[i]
                  ? spaces[i]->size()
                  : configs[i].Settings(names[i]).definition().parameter_space().size();
  }
  for (std::size_t j = 0; j < order.size(); ++j) order[j] = j;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return size[a / restarts] > size[b / restarts];
  });
  std::vector<double> margins;
  for (const StudyConfig& c : configs) margins.push_back(c.tuning.restart_margin);
  return fair_internal::TuneRestarts(
      names, restarts, spaces, logs, margins, order, o,
      [&](std::size_t i, const AutotuneOptions& a) { return Autotune(configs[i], a); });
}

}  // namespace

FairStudyResult RunFairStudy(const StudyConfig& config, const FairStudyOptions& o) {
  namespace fs = std::filesystem;
  const fs::path tuned_dir = o.out_dir / "tuned";
  fair_internal::CheckFreshOutput(o);
  // Every input checked before minutes of work.
  CheckFairSeeds(config, o.seeds_field, o.held_out_seeds_field);
  for (const std::string& name : config.controllers) {
    const ControllerSettings s = config.Settings(name);
    CheckTuningBudget(config.tuning, name, s.definition().parameter_space().size(),
                      o.budget_field);
  }
  fs::create_directories(tuned_dir);

  FairStudyResult r;
  r.held_out = HeldOutScenarioOf(config);
  const std::size_t n = config.controllers.size();
  std::vector<fs::path> logs;
  for (const std::string& name : config.controllers) {
    logs.push_back(tuned_dir / (name + ".yaml.evaluations.csv"));
  }
  const std::vector<TuningRestarts> first =
      TuneAll(std::vector<StudyConfig>(n, config), config.controllers,
              std::vector<std::optional<ParameterSpace>>(n), logs, o);
  for (std::size_t i = 0; i < n; ++i) {
    r.cascades.push_back(FairCascade{
        config.controllers[i], first[i].Best(), {}, {}, {}, {}, first[i], std::nullopt});
  }
  // Parameters at a bound: the search again in a box widened on those sides, from the
  // best set found.
  if (config.tuning.widen > 1.0) {
    const auto widened = fair_internal::WidenedSearches<StudyConfig>(
        config.controllers, first, config.tuning.widen, tuned_dir,
        [&](std::size_t, const AutotuneResult& best) {
          StudyConfig c = config;
          c.sections.insert_or_assign(best.tuned.name(), best.tuned);
          return c;
        },
        [&](const auto& configs, const auto& names, const auto& spaces,
            const auto& wlogs) { return TuneAll(configs, names, spaces, wlogs, o); });
    for (std::size_t i = 0; i < n; ++i) {
      if (!widened[i]) continue;
      FairCascade& c = r.cascades[i];
      c.widened = widened[i];
      // The widened search started from the first one's best: keep the hand-tuned
      // start and cost of the first, the tuned set of whichever is lower.
      fair_internal::KeepBetterWidened(c.tuning, *widened[i]);
    }
  }
  for (const FairCascade& c : r.cascades) {
    WriteFileAtomically(tuned_dir / (c.name + ".yaml"), [&](std::ostream& out) {
      out << TunedConfigYaml(config, c.tuning);
    });
  }

  // Evaluation: hand-tuned and tuned sets, tuning and held-out scenarios, full plant.
  const std::vector<std::uint64_t>& seeds = config.tuning.evaluation_seeds;
  const std::vector<std::uint64_t>& held_seeds = config.held_out.seeds;
  StudyConfig hand = config;
  StudyConfig tuned = config;
  for (const FairCascade& c : r.cascades)
    tuned.sections.insert_or_assign(c.name, c.tuning.tuned);
  StudyConfig hand_held_out = hand, tuned_held_out = tuned;
  hand_held_out.scenario = tuned_held_out.scenario = r.held_out;
  r.hand = RunStudyOverSeeds(hand, seeds, o.threads);
  r.tuned = RunStudyOverSeeds(tuned, seeds, o.threads);
  r.hand_held_out = RunStudyOverSeeds(hand_held_out, held_seeds, o.threads);
  r.tuned_held_out = RunStudyOverSeeds(tuned_held_out, held_seeds, o.threads);
  for (std::size_t i = 0; i < r.cascades.size(); ++i) {
    FairCascade& c = r.cascades[i];
    c.hand_cost = ComputeStats(Costs(r.hand[i], hand.scenario, config.tuning));
    c.tuned_cost = ComputeStats(Costs(r.tuned[i], tuned.scenario, config.tuning));
    c.hand_held_out =
        ComputeStats(Costs(r.hand_held_out[i], hand_held_out.scenario, config.tuning));
    c.tuned_held_out =
        ComputeStats(Costs(r.tuned_held_out[i], tuned_held_out.scenario, config.tuning));
  }
  const ClaimMargins& margins = config.claims.margins;
  r.hand_claims = CheckPaperClaims(r.hand, margins);
  r.tuned_claims = CheckPaperClaims(r.tuned, margins);
  r.hand_claims_held_out = CheckPaperClaims(r.hand_held_out, margins);
  r.tuned_claims_held_out = CheckPaperClaims(r.tuned_held_out, margins);
  r.hand_beyond = CheckBeyondPaperClaims(r.hand, margins);
  r.tuned_beyond = CheckBeyondPaperClaims(r.tuned, margins);
  r.hand_beyond_held_out = CheckBeyondPaperClaims(r.hand_held_out, margins);
  r.tuned_beyond_held_out = CheckBeyondPaperClaims(r.tuned_held_out, margins);

  // The adaptation without the confound of tuning: both MPCs with one set of parameters.
  const auto& names = config.controllers;
  if (std::find(names.begin(), names.end(), "ampc_lqg") != names.end() &&
      std::find(names.begin(), names.end(), "mpc_lqg") != names.end()) {
    const ControllerSettings ampc = tuned.Settings("ampc_lqg"),
                             mpc = tuned.Settings("mpc_lqg");
    for (const std::string& whose : {std::string("ampc_lqg"), std::string("mpc_lqg")}) {
      const ControllerSettings& from = whose == "ampc_lqg" ? ampc : mpc;
      StudyConfig c = tuned;
      c.controllers = {"ampc_lqg", "mpc_lqg"};
      c.sections.insert_or_assign("ampc_lqg", WithSharedFields(ampc, from));
      c.sections.insert_or_assign("mpc_lqg", WithSharedFields(mpc, from));
      for (const bool held : {false, true}) {
        StudyConfig cs = c;
        if (held) cs.scenario = r.held_out;
        const std::vector<ControllerSamples> s =
            RunStudyOverSeeds(cs, held ? held_seeds : seeds, o.threads);
        CrossTunedComparison x;
        x.parameters = whose;
        x.scenario = held ? "held_out" : "tuning";
        x.ampc = s[0];
        x.mpc = s[1];
        x.payload_iae_x =
            Paired(x.ampc, x.mpc, [](const RunMetrics& m) { return m.payload_iae_x; });
        const double duration = cs.scenario.duration;
        x.cost = Paired(x.ampc, x.mpc, [&](const RunMetrics& m) {
          return ScenarioCost(m, duration, config.tuning);
        });
        std::vector<double> base;
        for (std::size_t k = 0; k < x.ampc.runs.size() && k < x.mpc.runs.size(); ++k) {
          if (x.ampc.runs[k].error.empty() && x.mpc.runs[k].error.empty()) {
            base.push_back(x.mpc.runs[k].payload_iae_x);
          }
        }
        const double mpc_mean = ComputeStats(base).mean;
        x.payload_iae_x_percent =
            mpc_mean != 0.0 ? 100.0 * x.payload_iae_x.mean / mpc_mean : 0.0;
        x.claim = JudgeAdaptation(x.ampc, x.mpc, config.claims.margins);
        r.cross_tuned.push_back(std::move(x));
      }
    }
  }

  if (o.check_budget) {
    StudyConfig twice = config;
    if (twice.tuning.budget_per_parameter > 0) {
      twice.tuning.budget_per_parameter *= 2;
    } else {
      twice.tuning.budget *= 2;
    }
    FairStudyOptions o2 = o;
    o2.out_dir = o.out_dir / "budget_2x";
    o2.check_budget = false;
    o2.figures = false;
    if (o.progress) {
      o2.progress = [&](const std::string& line) { o.progress("(2B) " + line); };
    }
    const FairStudyResult r2 = RunFairStudy(twice, o2);
    const auto compare = [&](const std::string& where, const std::vector<ClaimCheck>& a,
                             const std::vector<ClaimCheck>& b) {
      for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) {
        r.budget_check.push_back({where, a[i].claim, a[i].verdict, b[i].verdict});
      }
    };
    compare("tuning", r.tuned_claims, r2.tuned_claims);
    compare("held_out", r.tuned_claims_held_out, r2.tuned_claims_held_out);
    compare("tuning, beyond the paper", r.tuned_beyond, r2.tuned_beyond);
    compare("held_out, beyond the paper", r.tuned_beyond_held_out,
            r2.tuned_beyond_held_out);
    for (std::size_t i = 0; i < r.cross_tuned.size() && i < r2.cross_tuned.size(); ++i) {
      const CrossTunedComparison& x = r.cross_tuned[i];
      compare("same parameters: " + ControllerLabel(x.parameters) + ", " + x.scenario,
              {x.claim}, {r2.cross_tuned[i].claim});
    }
  }

  Json cascades = Json::object();
  for (const FairCascade& c : r.cascades) {
    cascades[c.name] = {
        {"parameters", c.tuning.parameters.size()},
        {"tuning_plant", fair_internal::TuningJson(c.tuning)},
        {"search", RestartsJson(c.restarts)},
        {"widened", c.widened ? RestartsJson(*c.widened) : Json(nullptr)},
        {"converged", c.Final().converged},
        {"at_bound", BoundsJson(c.tuning.at_bound)},
        {"tuning_scenario",
         {{"hand", StatsJson(c.hand_cost)}, {"tuned", StatsJson(c.tuned_cost)}}},
        {"held_out",
         {{"hand", StatsJson(c.hand_held_out)}, {"tuned", StatsJson(c.tuned_held_out)}}}};
  }
  Json cross = Json::array();
  for (const CrossTunedComparison& x : r.cross_tuned) {
    cross.push_back({{"parameters", x.parameters},
                     {"scenario", x.scenario},
                     {"payload_iae_x_difference", StatsJson(x.payload_iae_x)},
                     {"payload_iae_x_difference_percent", x.payload_iae_x_percent},
                     {"cost_difference", StatsJson(x.cost)},
                     {"verdict", ToString(x.claim.verdict)},
                     {"observed", x.claim.observed}});
  }
  const TuningSettings& t = config.tuning;
  Json root;
  root["seeds"] = seeds;
  root["held_out_seeds"] = held_seeds;
  root["tuning"] = {{"plant", t.plant},
                    {"budget", t.budget},
                    {"budget_per_parameter", t.budget_per_parameter},
                    {"restarts", t.restarts},
                    {"restart_margin", t.restart_margin},
                    {"bound_tolerance", t.bound_tolerance},
                    {"widen", t.widen},
                    {"global", t.global},
                    {"local", t.local},
                    {"global_share", t.global_share},
                    {"seeds", t.seeds}};
  root["tuning_scenario"] = ScenarioJson(config.scenario, seeds);
  root["held_out_scenario"] = ScenarioJson(r.held_out, held_seeds);
  root["cascades"] = cascades;
  root["claims"] = {{"hand", ClaimsJson(r.hand_claims)},
                    {"tuned", ClaimsJson(r.tuned_claims)},
                    {"hand_held_out", ClaimsJson(r.hand_claims_held_out)},
                    {"tuned_held_out", ClaimsJson(r.tuned_claims_held_out)}};
  root["claims_beyond_the_paper"] = {
      {"hand", ClaimsJson(r.hand_beyond)},
      {"tuned", ClaimsJson(r.tuned_beyond)},
      {"hand_held_out", ClaimsJson(r.hand_beyond_held_out)},
      {"tuned_held_out", ClaimsJson(r.tuned_beyond_held_out)}};
  root["adaptation_same_parameters"] = cross;
  Json checks = Json::array();
  for (const BudgetCheck& b : r.budget_check) {
    checks.push_back({{"scenario", b.where},
                      {"claim", b.claim},
                      {"at_b", ToString(b.at_b)},
                      {"at_2b", ToString(b.at_2b)},
                      {"converged", b.same()}});
  }
  root["budget_check"] = checks;
  WriteFileAtomically(o.out_dir / "fair.json",
                      [&](std::ostream& out) { out << root.dump(2) << "\n"; });
  // The whole configuration the study ran, its held_out: section included.
  WriteFileAtomically(o.out_dir / "config.yaml",
                      [&](std::ostream& out) { out << StudyConfigYaml(config); });
  std::vector<std::string> figures;
  if (o.figures) {
    std::vector<std::string> args = {o.out_dir.string()};
    for (const FairCascade& c : r.cascades)
      args.push_back(c.name + "=" + ControllerLabel(c.name));
    for (const std::string& line : RunFigureScript("plot_fair.py", args)) {
      figures.push_back(fs::relative(line, o.out_dir).string());
    }
  }
  WriteFileAtomically(o.out_dir / "report.md",
                      [&](std::ostream& out) { out << ReportOf(config, r, figures); });
  return r;
}

}  // namespace ampc
