#include "ampc/studies/tuning/system_tuning.h"

#include <algorithm>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include <yaml-cpp/yaml.h>

#include "ampc/common/input_error.h"
#include "ampc/common/input_file.h"
#include "ampc/common/number_text.h"
#include "ampc/common/yaml_fields_internal.h"
#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/interrupt.h"
#include "ampc/studies/tuning/tuning_common_internal.h"

namespace ampc {

namespace system_tuning_internal {

// The keys of a tuning file that are not the study run's.
const std::vector<std::string>& TuningKeys() {
  static const std::vector<std::string> keys = {"tuning", "held_out", "claims"};
  return keys;
}

std::string YamlText(const YAML::Node& node) {
  YAML::Emitter out;
  out << node;
  return out.c_str();
}

// `root` without the tuning file's own sections.
YAML::Node StudyPart(const YAML::Node& root) {
  YAML::Node study(YAML::NodeType::Map);
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    const auto& own = TuningKeys();
    if (std::find(own.begin(), own.end(), key) != own.end()) continue;
    study[key] = YAML::Clone(kv.second);
  }
  return study;
}

// `e` with a field under `from` renamed under `to` (held_out's scenario fields).
InputError Renamed(const InputError& e, const std::string& from, const std::string& to) {
  std::string field = e.field();
  if (field.rfind(from, 0) == 0) field = to + field.substr(from.size());
  return InputError(e.file(), field, e.problem());
}

TuningSettings ParseTuning(const YAML::Node& node, const std::string& file) {
  if (!node.IsMap()) throw InputError(file, "tuning", "expected a mapping");
  for (const char* robot : {"plant", "payloads", "w_theta"}) {
    if (node[robot]) {
      throw InputError(file, std::string("tuning.") + robot,
                       "concerns the robot's study only; on any plant the cost is "
                       "iae_total + w_u·ISCI (+ fall_penalty on a failure)");
    }
  }
  // The robot's parser checks every other key (names, ranges, the budget rule).
  YAML::Node wrapper;
  wrapper["tuning"] = node;
  return ParseStudyConfig(YamlText(wrapper), file).tuning;
}

}  // namespace system_tuning_internal

namespace sti = system_tuning_internal;

ControllerSettings SystemTuningConfig::Settings(const std::string& name,
                                                const std::string& field) const {
  for (const ControllerSettings& s : study.controllers) {
    if (s.name() == name) return s;
  }
  return ControllerSettings(GetController(name, field));
}

bool IsSystemFile(const std::filesystem::path& path) {
  try {
    const YAML::Node root = yaml::LoadFile(path.string());
    return root.IsMap() && root["plant"] && root["plant"].IsMap() &&
           root["plant"]["model"];
  } catch (const std::exception&) {
    return false;
  }
}

SystemTuningConfig ParseSystemTuningConfig(const std::string& text,
                                           const std::string& file,
                                           const std::string& plant) {
  const YAML::Node root = yaml::LoadText(text, file);
  if (!root.IsMap()) {
    throw InputError(file, "",
                     "expected a mapping (plant, controllers, scenario, tuning)");
  }
  SystemTuningConfig c;
  c.source = file;
  const YAML::Node study = sti::StudyPart(root);
  c.study = ParseSystemStudyConfig(sti::YamlText(study), file, plant);
  c.study_yaml = SystemStudyConfigYaml(c.study);
  if (root["tuning"]) c.tuning = sti::ParseTuning(root["tuning"], file);
  if (const YAML::Node h = root["held_out"]) {
    if (!h.IsMap()) throw InputError(file, "held_out", "expected a mapping");
    YAML::Node scenario = study["scenario"] ? YAML::Clone(study["scenario"])
                                            : YAML::Node(YAML::NodeType::Map);
    bool any = false;
    for (const auto& kv : h) {
      const std::string key = kv.first.as<std::string>();
      if (key == "seeds") continue;
      scenario[key] = YAML::Clone(kv.second);
      any = true;
    }
    if (h["seeds"]) c.held_out_seeds = yaml::SeedList(h["seeds"], file, "held_out.seeds");
    if (any) {
      YAML::Node held = YAML::Clone(study);
      held["scenario"] = scenario;
      try {
        c.held_out = ParseSystemStudyConfig(sti::YamlText(held), file, plant).scenario;
      } catch (const InputError& e) {
        throw sti::Renamed(e, "scenario", "held_out");
      }
    }
  }
  if (const YAML::Node cl = root["claims"]) {
    yaml::RejectUnknownKeys(cl, {"margin"}, file, "claims");
    if (cl["margin"]) {
      c.margin = yaml::Number(cl["margin"], file, "claims.margin");
      if (!(c.margin >= 0.0 && c.margin <= 1.0)) {
        throw InputError(file, "claims.margin", "must be in [0, 1]");
      }
    }
  }
  return c;
}

SystemTuningConfig LoadSystemTuningConfig(const std::filesystem::path& path,
                                          const std::string& plant) {
  return ParseSystemTuningConfig(ReadInputFile(path), path.string(), plant);
}

double SystemScenarioCost(const SystemMetrics& m, double duration,
                          const TuningSettings& t) {
  double j = m.iae_total + t.w_u * m.isci;
  if (m.failed) j += t.fall_penalty * (2.0 - m.failed_at.value_or(0.0) / duration);
  return j;
}

SystemRunResult RunSystemController(const ControllerSettings& settings,
                                    const SystemStudyConfig& study,
                                    const SystemScenario& scenario) {
  SystemStudyConfig s = study;
  s.scenario = scenario;
  const std::unique_ptr<SystemController> controller =
      settings.BuildSystem(MakeSystemContext(s));
  return RunSystemLoop(*study.plant, study.parameters, scenario, *controller);
}

double SystemTuningCostOf(const SystemTuningConfig& config,
                          const ControllerSettings& settings, JobRunner& runner,
                          std::string* failure) {
  const TuningSettings& t = config.tuning;
  std::vector<std::size_t> jobs(t.seeds.size());
  for (std::size_t i = 0; i < jobs.size(); ++i) jobs[i] = i;
  // Each run's cost as round-trip text, then why it failed ("" when it did not).
  const std::vector<std::string> texts = runner.Run(jobs, [&](std::size_t i) {
    SystemScenario s = config.study.scenario;
    s.seed = t.seeds[i];
    double cost = FailedCost(t);
    std::string why;
    try {
      SystemRunResult r = RunSystemController(settings, config.study, s);
      r.rows.clear();
      const SystemMetrics& m = r.metrics;
      if (m.diverged) {
        why = "the simulation diverged: " + m.divergence;
      } else if (!m.error.empty()) {
        why = m.error;
      } else {
        cost = SystemScenarioCost(m, s.duration, t);
      }
    } catch (const Interrupted&) {
      throw;
    } catch (const std::exception& e) {
      why = e.what();  // a design or run that fails scores as failed
    }
    return NumberText(cost) + "\n" + why;
  });
  return tuning_internal::CombineCosts(texts, t.robust, failure);
}

AutotuneResult AutotuneSystem(const SystemTuningConfig& config,
                              const AutotuneOptions& options) {
  const ControllerSettings hand = config.Settings(options.controller);
  if (!hand.definition().build_system) {
    throw InputError("", "--controller",
                     "'" + options.controller +
                         "' runs on the robot's cascade loop only (no any-plant form)");
  }
  // The run is the study part and the tuning settings: both identify its log.
  std::ostringstream id;
  id << config.study_yaml << "\n# tuning: budget " << config.tuning.budget << "/"
     << config.tuning.budget_per_parameter << " " << config.tuning.global << " "
     << config.tuning.local << " " << NumberText(config.tuning.global_share) << " w_u "
     << NumberText(config.tuning.w_u) << " penalty "
     << NumberText(config.tuning.fall_penalty) << " " << config.tuning.robust << " seed "
     << config.tuning.seed << " seeds";
  for (std::uint64_t s : config.tuning.seeds) id << " " << s;
  const TuningProblem problem{.start = hand,
                              .tuning = config.tuning,
                              .configuration = id.str(),
                              .cost =
                                  [&config](const ControllerSettings& s,
                                            JobRunner& runner, std::string* failure) {
                                    return SystemTuningCostOf(config, s, runner, failure);
                                  },
                              .failed_cost = FailedCost(config.tuning)};
  return AutotuneProblem(problem, options);
}

TuningRestarts AutotuneSystemRestarts(const SystemTuningConfig& config,
                                      const AutotuneOptions& options) {
  return tuning_internal::RunRestarts(
      config.tuning.restarts, config.tuning.restart_margin, options,
      [&config](const AutotuneOptions& o) { return AutotuneSystem(config, o); });
}

std::string TunedSystemConfigYaml(const SystemTuningConfig& config,
                                  const AutotuneResult& result) {
  SystemStudyConfig study = config.study;
  const std::string name = result.tuned.name();
  bool listed = false;
  for (ControllerSettings& c : study.controllers) {
    if (c.name() == name) {
      c = result.tuned;
      listed = true;
    }
  }
  if (!listed) study.controllers.push_back(result.tuned);
  const TuningSettings& t = config.tuning;
  return tuning_internal::TunedHeader(
             result, t, "the plant " + config.study.plant_name,
             "iae_total + " + NumberText(t.w_u) + "·ISCI (+ failure penalty)") +
         SystemStudyConfigYaml(study);
}

}  // namespace ampc
