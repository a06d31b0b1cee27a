#include "ampc/studies/tuning/fair_study.h"

#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "ampc/common/input_error.h"
#include "ampc/common/number_text.h"
#include "ampc/studies/engine/output_file.h"
#include "ampc/studies/engine/study_engine.h"
#include "ampc/studies/sweeps/job_runner.h"

namespace ampc {

Scenario HeldOutScenario() {
  Scenario s = PaperScenario();
  s.duration = 150.0;
  s.reference.points = {{0, 0}, {5, -0.5}, {45, 1.5}, {110, 0}};
  s.payload.points = {{0, 0}, {80, 0.15}, {95, 0.05}};
  s.initial_deg = {-15.0, 10.0, 10.0, 10.0};
  return s;
}

namespace {

using Json = nlohmann::ordered_json;

std::vector<double> Costs(const ControllerSamples& s, const Scenario& scenario,
                          const TuningSettings& t) {
  std::vector<double> c;
  for (const RunMetrics& m : s.runs) {
    if (m.error.empty()) c.push_back(ScenarioCost(m, scenario.duration, t));  // no data
  }
  return c;
}

Json StatsJson(const SampleStats& s) {
  return Json{
      {"n", s.n}, {"mean", s.mean}, {"std", s.std}, {"ci95", {s.ci_low, s.ci_high}}};
}

Json ClaimsJson(const std::vector<ClaimCheck>& checks) {
  Json a = Json::array();
  for (const ClaimCheck& c : checks) {
    a.push_back(
        {{"claim", c.claim}, {"verdict", ToString(c.verdict)}, {"observed", c.observed}});
  }
  return a;
}

// Rounded to 3 decimals, for tables.
std::string Short(double v) { return NumberText(std::round(v * 1000.0) / 1000.0); }

std::string Mean(const SampleStats& s) {
  return Short(s.mean) + " ± " + Short(s.ci_high - s.mean);
}

std::string ReportOf(const StudyConfig& config, const FairStudyOptions& o,
                     const FairStudyResult& r) {
  const TuningSettings& t = config.tuning;
  std::ostringstream md;
  md << "# ampc study fair: every cascade tuned the same way\n\n";
  md << "Each cascade's registered parameters (inner and outer loops) were tuned by "
        "`ampc "
        "autotune` with the same budget of "
     << t.budget << " evaluations (" << t.global << ", then " << t.local << ") on the "
     << t.plant << " plant, the same cost J = IAE_x + " << NumberText(t.w_theta)
     << "·IAE_θ + " << NumberText(t.w_u) << "·ISCI (+ a fall penalty "
     << NumberText(t.fall_penalty) << "·(2 − t_fall/T)), " << t.robust
     << " over noise seed(s)";
  for (std::uint64_t s : t.seeds) md << " " << s;
  md << ". Hand-tuned and tuned sets are then evaluated on the full plant over "
     << o.seeds.size() << " noise seeds on the tuning scenario, and over "
     << o.held_out_seeds.size()
     << " other seeds on a held-out scenario (other references, payload schedule and "
        "initial tilt) that the tuning never saw. Mean ± half-width of the 95 % "
        "confidence "
        "interval.\n\n";
  md << "| cascade | J tuning plant: hand → tuned | J tuning scenario: hand | tuned | J "
        "held "
        "out: hand | tuned |\n|---|---|---|---|---|---|\n";
  for (const FairCascade& c : r.cascades) {
    md << "| " << ControllerLabel(c.name) << " | " << Short(c.tuning.hand_cost) << " → "
       << Short(c.tuning.tuned_cost) << " | " << Mean(c.hand_cost) << " | "
       << Mean(c.tuned_cost) << " | " << Mean(c.hand_held_out) << " | "
       << Mean(c.tuned_held_out) << " |\n";
  }
  md << "\n## The paper's claims, hand-tuned\n\nTuning scenario:\n\n"
     << ClaimsMarkdown(r.hand_claims) << "\nHeld-out scenario:\n\n"
     << ClaimsMarkdown(r.hand_claims_held_out);
  md << "\n## The paper's claims, every cascade autotuned\n\nTuning scenario:\n\n"
     << ClaimsMarkdown(r.tuned_claims) << "\nHeld-out scenario:\n\n"
     << ClaimsMarkdown(r.tuned_claims_held_out);
  md << "\n## Over seeds, tuning scenario: hand-tuned\n" << StatisticsMarkdown(r.hand);
  md << "\n## Over seeds, tuning scenario: autotuned\n" << StatisticsMarkdown(r.tuned);
  md << "\n## Over seeds, held-out scenario: hand-tuned\n"
     << StatisticsMarkdown(r.hand_held_out);
  md << "\n## Over seeds, held-out scenario: autotuned\n"
     << StatisticsMarkdown(r.tuned_held_out);
  md << "\n" << MetricDefinitions();
  md << "\nThe tuned configurations are in tuned/NAME.yaml (each loads with `ampc study "
        "paper "
        "--config`), every evaluation of the search in "
        "tuned/NAME.yaml.evaluations.csv.\n";
  return md.str();
}

}  // namespace

FairStudyResult RunFairStudy(const StudyConfig& config, const FairStudyOptions& o) {
  namespace fs = std::filesystem;
  const fs::path tuned_dir = o.out_dir / "tuned";
  if (!o.resume) {
    try {
      OutputFolder::Check(o.out_dir, {});  // new or empty: a fresh run mixes with nothing
    } catch (const InputError& e) {
      throw InputError(
          e.file(), "",
          e.problem() + "; to continue an interrupted run there, add --resume");
    }
  }
  fs::create_directories(tuned_dir);

  FairStudyResult r;
  r.cascades =
      RunJobs<FairCascade>(config.controllers.size(), o.threads, [&](std::size_t i) {
        const std::string& name = config.controllers[i];
        AutotuneOptions a;
        a.controller = name;
        a.threads = 1;
        a.log = tuned_dir / (name + ".yaml.evaluations.csv");
        a.resume = o.resume;
        FairCascade c{name, Autotune(config, a), {}, {}, {}, {}};
        WriteFileAtomically(tuned_dir / (name + ".yaml"), [&](std::ostream& out) {
          out << TunedConfigYaml(config, c.tuning);
        });
        if (o.progress) {
          o.progress("study fair: " + name + " tuned, J " +
                     NumberText(c.tuning.hand_cost) + " → " +
                     NumberText(c.tuning.tuned_cost));
        }
        return c;
      });

  // Evaluation: hand-tuned and tuned sets, tuning and held-out scenarios, full plant.
  StudyConfig hand = config;
  StudyConfig tuned = config;
  for (const FairCascade& c : r.cascades)
    tuned.sections.insert_or_assign(c.name, c.tuning.tuned);
  StudyConfig hand_held_out = hand, tuned_held_out = tuned;
  hand_held_out.scenario = tuned_held_out.scenario = HeldOutScenario();
  r.hand = RunStudyOverSeeds(hand, o.seeds, o.threads);
  r.tuned = RunStudyOverSeeds(tuned, o.seeds, o.threads);
  r.hand_held_out = RunStudyOverSeeds(hand_held_out, o.held_out_seeds, o.threads);
  r.tuned_held_out = RunStudyOverSeeds(tuned_held_out, o.held_out_seeds, o.threads);
  for (std::size_t i = 0; i < r.cascades.size(); ++i) {
    FairCascade& c = r.cascades[i];
    c.hand_cost = ComputeStats(Costs(r.hand[i], hand.scenario, config.tuning));
    c.tuned_cost = ComputeStats(Costs(r.tuned[i], tuned.scenario, config.tuning));
    c.hand_held_out =
        ComputeStats(Costs(r.hand_held_out[i], hand_held_out.scenario, config.tuning));
    c.tuned_held_out =
        ComputeStats(Costs(r.tuned_held_out[i], tuned_held_out.scenario, config.tuning));
  }
  r.hand_claims = CheckPaperClaims(r.hand);
  r.tuned_claims = CheckPaperClaims(r.tuned);
  r.hand_claims_held_out = CheckPaperClaims(r.hand_held_out);
  r.tuned_claims_held_out = CheckPaperClaims(r.tuned_held_out);

  Json cascades = Json::object();
  for (const FairCascade& c : r.cascades) {
    cascades[c.name] = {
        {"tuning_plant",
         {{"hand", c.tuning.hand_cost},
          {"tuned", c.tuning.tuned_cost},
          {"evaluations", c.tuning.evaluations}}},
        {"tuning_scenario",
         {{"hand", StatsJson(c.hand_cost)}, {"tuned", StatsJson(c.tuned_cost)}}},
        {"held_out",
         {{"hand", StatsJson(c.hand_held_out)}, {"tuned", StatsJson(c.tuned_held_out)}}}};
  }
  Json root;
  root["seeds"] = o.seeds;
  root["held_out_seeds"] = o.held_out_seeds;
  root["cascades"] = cascades;
  root["claims"] = {{"hand", ClaimsJson(r.hand_claims)},
                    {"tuned", ClaimsJson(r.tuned_claims)},
                    {"hand_held_out", ClaimsJson(r.hand_claims_held_out)},
                    {"tuned_held_out", ClaimsJson(r.tuned_claims_held_out)}};
  WriteFileAtomically(o.out_dir / "fair.json",
                      [&](std::ostream& out) { out << root.dump(2) << "\n"; });
  WriteFileAtomically(o.out_dir / "report.md",
                      [&](std::ostream& out) { out << ReportOf(config, o, r); });
  return r;
}

}  // namespace ampc
