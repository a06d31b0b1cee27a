#include "ampc/studies/engine/study_config.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "ampc/common/number_text.h"
#include "ampc/common/yaml_fields_internal.h"
#include "ampc/studies/engine/controller_list_internal.h"

namespace ampc {

namespace {

using yaml::Number;

void ParseScenario(const YAML::Node& node, const std::string& file, Scenario* s) {
  yaml::RejectUnknownKeys(node,
                          {"duration", "ts", "plant", "initial_deg", "reference",
                           "payload", "noise", "torque_limit"},
                          file, "scenario");
  if (node["duration"]) s->duration = Number(node["duration"], file, "scenario.duration");
  if (node["ts"]) s->ts = Number(node["ts"], file, "scenario.ts");
  if (node["plant"]) {
    s->plant =
        yaml::As<std::string>(node["plant"], file, "scenario.plant", "full or rigid");
  }
  if (node["initial_deg"]) {
    const YAML::Node& a = node["initial_deg"];
    if (!a.IsSequence() || a.size() == 0) {
      throw InputError(file, "scenario.initial_deg",
                       "expected a list of angles, one per link [θ0, θ1, ...]");
    }
    s->initial_deg.clear();
    for (std::size_t i = 0; i < a.size(); ++i) {
      s->initial_deg.push_back(Number(a[i], file, "scenario.initial_deg"));
    }
  }
  if (node["reference"]) {
    s->reference.points = yaml::Pairs(node["reference"], file, "scenario.reference");
  }
  if (node["payload"]) {
    s->payload.points = yaml::Pairs(node["payload"], file, "scenario.payload");
  }
  if (node["noise"]) {
    const YAML::Node& n = node["noise"];
    yaml::RejectUnknownKeys(n, {"seed", "sigma_x", "sigma_theta"}, file,
                            "scenario.noise");
    if (n["seed"]) {
      s->noise.seed = yaml::As<std::uint64_t>(n["seed"], file, "scenario.noise.seed",
                                              "a non-negative integer");
    }
    if (n["sigma_x"])
      s->noise.sigma_x = Number(n["sigma_x"], file, "scenario.noise.sigma_x");
    if (n["sigma_theta"]) {
      s->noise.sigma_theta = Number(n["sigma_theta"], file, "scenario.noise.sigma_theta");
    }
  }
  if (node["torque_limit"]) {
    s->torque_limit = Number(node["torque_limit"], file, "scenario.torque_limit");
  }
  try {
    s->Validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(file, "scenario", e.what());
  }
}

// The budget rule, the restarts, the at-bound and widening settings of `tuning`.
void ParseTuningRestarts(const YAML::Node& node, const std::string& file,
                         TuningSettings* t) {
  const auto integer = [&](const char* key, int* v, int min) {
    if (!node[key]) return;
    const std::string field = std::string("tuning.") + key;
    *v = yaml::As<int>(node[key], file, field, "an integer");
    if (*v < min) throw InputError(file, field, "must be >= " + std::to_string(min));
  };
  // A flat budget given alone means a flat budget (files written before the
  // per-parameter rule); given both, the per-parameter rule wins unless it is 0.
  if (node["budget"] && !node["budget_per_parameter"]) t->budget_per_parameter = 0;
  integer("budget_per_parameter", &t->budget_per_parameter, 0);
  integer("restarts", &t->restarts, 1);
  const auto number = [&](const char* key, double* v, double min, double max) {
    if (!node[key]) return;
    const std::string field = std::string("tuning.") + key;
    *v = Number(node[key], file, field);
    if (!(*v >= min && *v <= max)) {
      throw InputError(file, field,
                       "must be in [" + NumberText(min) + ", " + NumberText(max) + "]");
    }
  };
  number("restart_margin", &t->restart_margin, 0.0, 1e6);
  number("bound_tolerance", &t->bound_tolerance, 0.0, 0.5);
  number("widen", &t->widen, 1.0, 1e6);
  if (node["evaluation_seeds"]) {
    t->evaluation_seeds =
        yaml::SeedList(node["evaluation_seeds"], file, "tuning.evaluation_seeds");
  }
}

// Section `held_out`: the fields given (over config->scenario's noise), then the seeds;
// the resolved scenario must be valid.
void ParseHeldOut(const YAML::Node& node, const std::string& file, StudyConfig* config) {
  yaml::RejectUnknownKeys(node,
                          {"duration", "ts", "plant", "initial_deg", "reference",
                           "payload", "noise", "torque_limit", "seeds"},
                          file, "held_out");
  HeldOutSettings& h = config->held_out;
  if (node["duration"]) h.duration = Number(node["duration"], file, "held_out.duration");
  if (node["ts"]) h.ts = Number(node["ts"], file, "held_out.ts");
  if (node["torque_limit"]) {
    h.torque_limit = Number(node["torque_limit"], file, "held_out.torque_limit");
  }
  if (node["plant"]) {
    h.plant =
        yaml::As<std::string>(node["plant"], file, "held_out.plant", "full or rigid");
  }
  if (node["initial_deg"]) {
    const YAML::Node& a = node["initial_deg"];
    if (!a.IsSequence() || a.size() == 0) {
      throw InputError(file, "held_out.initial_deg",
                       "expected a list of angles, one per link [θ0, θ1, ...]");
    }
    h.initial_deg.emplace();
    for (std::size_t i = 0; i < a.size(); ++i) {
      h.initial_deg->push_back(Number(a[i], file, "held_out.initial_deg"));
    }
  }
  if (node["reference"]) {
    h.reference =
        HeldSchedule{yaml::Pairs(node["reference"], file, "held_out.reference")};
  }
  if (node["payload"]) {
    h.payload = HeldSchedule{yaml::Pairs(node["payload"], file, "held_out.payload")};
  }
  if (node["noise"]) {
    const YAML::Node& n = node["noise"];
    yaml::RejectUnknownKeys(n, {"seed", "sigma_x", "sigma_theta"}, file,
                            "held_out.noise");
    SensorNoise noise = h.noise.value_or(config->scenario.noise);
    if (n["seed"]) {
      noise.seed = yaml::As<std::uint64_t>(n["seed"], file, "held_out.noise.seed",
                                           "a non-negative integer");
    }
    if (n["sigma_x"])
      noise.sigma_x = Number(n["sigma_x"], file, "held_out.noise.sigma_x");
    if (n["sigma_theta"]) {
      noise.sigma_theta = Number(n["sigma_theta"], file, "held_out.noise.sigma_theta");
    }
    h.noise = noise;
  }
  if (node["seeds"]) h.seeds = yaml::SeedList(node["seeds"], file, "held_out.seeds");
  try {
    HeldOutScenarioOf(*config).Validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(file, "held_out", e.what());
  }
}

void ParseTuning(const YAML::Node& node, const std::string& file, TuningSettings* t) {
  yaml::RejectUnknownKeys(
      node,
      {"plant", "budget", "global", "local", "global_share", "seeds", "payloads",
       "robust", "w_theta", "w_u", "fall_penalty", "seed", "budget_per_parameter",
       "restarts", "restart_margin", "bound_tolerance", "widen", "evaluation_seeds"},
      file, "tuning");
  const auto word = [&](const char* key, std::string* v,
                        const std::vector<std::string>& choices) {
    if (!node[key]) return;
    const std::string field = std::string("tuning.") + key;
    *v = yaml::As<std::string>(node[key], file, field, "a word");
    if (std::find(choices.begin(), choices.end(), *v) == choices.end()) {
      std::string list;
      for (const std::string& c : choices) list += (list.empty() ? "" : ", ") + c;
      throw InputError(file, field, "'" + *v + "' is not one of " + list);
    }
  };
  const auto number = [&](const char* key, double* v, double min) {
    if (!node[key]) return;
    const std::string field = std::string("tuning.") + key;
    *v = Number(node[key], file, field);
    if (!(*v >= min)) throw InputError(file, field, "must be >= " + NumberText(min));
  };
  word("plant", &t->plant, {"full", "rigid"});
  word("global", &t->global, {"direct_l", "crs2", "esch", "isres", "none"});
  word("local", &t->local, {"bobyqa", "sbplx", "neldermead", "none"});
  word("robust", &t->robust, {"mean", "worst"});
  if (node["budget"]) {
    t->budget = yaml::As<int>(node["budget"], file, "tuning.budget", "an integer");
    if (t->budget < 2) throw InputError(file, "tuning.budget", "must be >= 2");
  }
  number("global_share", &t->global_share, 0.0);
  if (t->global_share > 1.0)
    throw InputError(file, "tuning.global_share", "must be <= 1");
  number("w_theta", &t->w_theta, 0.0);
  number("w_u", &t->w_u, 0.0);
  number("fall_penalty", &t->fall_penalty, 0.0);
  if (!std::isfinite(3.0 * t->fall_penalty)) {  // a failed run's cost, FailedCost
    throw InputError(file, "tuning.fall_penalty",
                     "is so large that a failed run's cost (3 × fall_penalty) overflows");
  }
  if (node["seed"]) {
    t->seed = yaml::As<std::uint64_t>(node["seed"], file, "tuning.seed",
                                      "a non-negative integer");
  }
  if (node["payloads"]) {
    const YAML::Node& p = node["payloads"];
    if (!p.IsSequence()) {
      throw InputError(file, "tuning.payloads", "expected a list of payload schedules");
    }
    t->payloads.clear();
    for (std::size_t i = 0; i < p.size(); ++i) {
      const std::string field = "tuning.payloads[" + std::to_string(i) + "]";
      HeldSchedule h{yaml::Pairs(p[i], file, field)};
      try {
        h.Validate(field);
      } catch (const std::invalid_argument& e) {
        throw InputError(file, field, e.what());
      }
      for (const auto& [time, kg] : h.points) {
        if (kg < 0.0) throw InputError(file, field, "a mass is negative");
      }
      t->payloads.push_back(h);
    }
  }
  // A repeated seed would weigh one noise realization twice in the tuning cost.
  if (node["seeds"]) t->seeds = yaml::SeedList(node["seeds"], file, "tuning.seeds");
  ParseTuningRestarts(node, file, t);
}

void ParseClaims(const YAML::Node& node, const std::string& file, ClaimSettings* c) {
  yaml::RejectUnknownKeys(node, {"margins"}, file, "claims");
  if (!node["margins"]) return;
  const YAML::Node& m = node["margins"];
  yaml::RejectUnknownKeys(m, {"iae_x", "ise_x", "payload_iae_x", "isci"}, file,
                          "claims.margins");
  const auto margin = [&](const char* key, double* v) {
    if (!m[key]) return;
    const std::string field = std::string("claims.margins.") + key;
    *v = Number(m[key], file, field);
    if (!(*v >= 0.0 && *v <= 1.0)) {
      throw InputError(file, field, "must be in [0, 1] (a share of the reference mean)");
    }
  };
  margin("iae_x", &c->margins.iae_x);
  margin("ise_x", &c->margins.ise_x);
  margin("payload_iae_x", &c->margins.payload_iae_x);
  margin("isci", &c->margins.isci);
}

void ParseComputeTime(const YAML::Node& node, const std::string& file,
                      ComputeSettings* c) {
  const auto time = [&](const YAML::Node& v, const std::string& field) {
    const double t = Number(v, file, field);
    if (!(std::isfinite(t) && t >= 0.0)) {
      throw InputError(file, field, "must be a finite time >= 0 (s)");
    }
    return t;
  };
  c->times.clear();
  if (node.IsScalar()) {
    c->times["default"] = time(node, "simulation.compute_time");
    return;
  }
  if (!node.IsMap()) {
    throw InputError(file, "simulation.compute_time",
                     "expected a time (s) or a mapping {default: s, CONTROLLER: s}");
  }
  std::vector<std::string> keys = RegisteredControllers();
  keys.emplace_back("default");
  yaml::RejectUnknownKeys(node, keys, file, "simulation.compute_time");
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    c->times[key] = time(kv.second, "simulation.compute_time." + key);
  }
}

void ParseSimulation(const YAML::Node& node, const std::string& file, double ts,
                     PlantIntegration* i) {
  yaml::RejectUnknownKeys(node, {"integrator", "dt", "rtol", "compute", "compute_time"},
                          file, "simulation");
  if (node["integrator"]) {
    const std::string name = yaml::As<std::string>(
        node["integrator"], file, "simulation.integrator", "rk4 or rk45");
    try {
      i->integrator = ParseIntegratorKind(name);
    } catch (const std::invalid_argument&) {
      throw InputError(file, "simulation.integrator",
                       "'" + name + "' is not rk4 or rk45");
    }
  }
  if (node["dt"]) i->dt = Number(node["dt"], file, "simulation.dt");
  if (!(i->dt > 0.0 && i->dt <= ts * (1.0 + 1e-12))) {
    throw InputError(file, "simulation.dt", "must be in (0, scenario.ts]");
  }
  if (node["rtol"]) i->rtol = Number(node["rtol"], file, "simulation.rtol");
  if (!(i->rtol > 0.0 && i->rtol < 1.0)) {
    throw InputError(file, "simulation.rtol", "must be in (0, 1)");
  }
  if (node["compute"]) {
    const std::string name = yaml::As<std::string>(
        node["compute"], file, "simulation.compute", "none, measured or model");
    try {
      i->compute.mode = ParseComputeMode(name);
    } catch (const std::invalid_argument&) {
      throw InputError(file, "simulation.compute",
                       "'" + name + "' is not none, measured or model");
    }
  }
  if (node["compute_time"]) {
    if (i->compute.mode != ComputeMode::kModel) {
      throw InputError(file, "simulation.compute_time",
                       "is only read with compute: model");
    }
    ParseComputeTime(node["compute_time"], file, &i->compute);
  } else if (i->compute.mode != ComputeMode::kModel) {
    i->compute.times.clear();
  }
}

void ParseUncertainty(const YAML::Node& node, const std::string& file,
                      UncertaintySettings* u) {
  if (node.IsNull()) return;
  if (!node.IsMap()) throw InputError(file, "uncertainty", "expected a mapping");
  yaml::RejectUnknownKeys(node, {"plant"}, file, "uncertainty");
  if (node["plant"])
    u->plant = ParsePlantSpread(node["plant"], file, "uncertainty.plant");
}

// --- Controller sections, read and written by their fields' key paths ---------------

const SettingSpec* FindSpec(const ControllerSettings& s, const std::string& key) {
  for (const SettingSpec& f : s.definition().settings) {
    if (f.key == key) return &f;
  }
  return nullptr;
}

// The keys of the level `prefix` ("" or "inner.") of a section, in definition order.
std::vector<std::string> LevelKeys(const ControllerSettings& s,
                                   const std::string& prefix) {
  std::vector<std::string> keys;
  for (const SettingSpec& f : s.definition().settings) {
    if (f.key.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = f.key.substr(prefix.size());
    const std::string first = rest.substr(0, rest.find('.'));
    if (std::find(keys.begin(), keys.end(), first) == keys.end()) keys.push_back(first);
  }
  return keys;
}

void SetFromYaml(const YAML::Node& v, const SettingSpec& spec, const std::string& file,
                 const std::string& field, ControllerSettings* s) {
  switch (spec.kind) {
    case SettingKind::kNumber:
      s->SetNumber(spec.key, Number(v, file, field));
      break;
    case SettingKind::kInteger:
      s->SetNumber(spec.key, yaml::As<int>(v, file, field, "an integer"));
      break;
    case SettingKind::kFlag:
      s->SetFlag(spec.key, yaml::As<bool>(v, file, field, "true or false"));
      break;
    case SettingKind::kText: {
      if (!v.IsScalar()) throw InputError(file, field, "expected a word");
      std::string text = v.as<std::string>();
      if (spec.is_path && !text.empty() && std::filesystem::path(text).is_relative()) {
        // From the configuration file's folder (a text origin has none: as given).
        const std::filesystem::path folder = std::filesystem::path(file).parent_path();
        if (!folder.empty() || std::filesystem::is_regular_file(file)) {
          text = std::filesystem::absolute(folder / text).lexically_normal().string();
        }
      }
      s->SetText(spec.key, text);
      break;
    }
    case SettingKind::kNumbers: {
      std::vector<double> list;
      if (v.IsSequence()) {
        for (std::size_t i = 0; i < v.size(); ++i)
          list.push_back(Number(v[i], file, field));
      } else {
        list.push_back(Number(v, file, field));
      }
      s->SetNumbers(spec.key, list);
      break;
    }
  }
}

// Reads the map `node` at key path `prefix` ("" or "inner.") of the section.
void ParseSectionLevel(const YAML::Node& node, const std::string& file,
                       const std::string& prefix, ControllerSettings* s) {
  const std::string here =
      prefix.empty() ? s->name() : s->name() + "." + prefix.substr(0, prefix.size() - 1);
  yaml::RejectUnknownKeys(node, LevelKeys(*s, prefix), file, here);
  for (const auto& kv : node) {
    const std::string key = prefix + kv.first.as<std::string>();
    const SettingSpec* spec = FindSpec(*s, key);
    if (spec == nullptr) {  // a group of fields
      ParseSectionLevel(kv.second, file, key + ".", s);
      continue;
    }
    try {
      SetFromYaml(kv.second, *spec, file, s->name() + "." + key, s);
    } catch (const InputError& e) {
      if (!e.file().empty()) throw;
      throw InputError(file, s->name() + "." + e.field(), e.problem());
    }
  }
}

ControllerSettings ParseSection(const YAML::Node& node, const std::string& file,
                                ControllerSettings s) {
  if (!node.IsNull()) ParseSectionLevel(node, file, "", &s);
  try {
    s.Validate();
  } catch (const InputError& e) {
    throw InputError(file, s.name() + "." + e.field(), e.problem());
  }
  return s;
}

std::string Quoted(const std::string& text) {
  std::string q = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') q += '\\';
    q += c;
  }
  return q + "\"";
}

std::string ValueText(const ControllerSettings& s, const SettingSpec& f) {
  switch (f.kind) {
    case SettingKind::kNumber:
    case SettingKind::kInteger:
      return NumberText(s.Number(f.key));
    case SettingKind::kFlag:
      return s.Flag(f.key) ? "true" : "false";
    case SettingKind::kText:
      return Quoted(s.Text(f.key));
    case SettingKind::kNumbers:
      return NumberListText(s.Numbers(f.key));
  }
  return "";
}

void EmitLevel(const ControllerSettings& s, const std::string& prefix, int indent,
               std::string* out) {
  for (const std::string& key : LevelKeys(s, prefix)) {
    *out += std::string(static_cast<std::size_t>(indent), ' ') + key + ":";
    if (const SettingSpec* f = FindSpec(s, prefix + key)) {
      *out += " " + ValueText(s, *f) + "\n";
    } else {
      *out += "\n";
      EmitLevel(s, prefix + key + ".", indent + 2, out);
    }
  }
}

StudyConfig FromNode(const YAML::Node& root, const std::string& file) {
  StudyConfig config;
  config.source = file;
  if (root.IsNull()) return config;
  std::vector<std::string> top = {"scenario",   "plant",  "controllers", "tuning",
                                  "simulation", "claims", "uncertainty", "held_out"};
  for (const std::string& c : RegisteredControllers()) top.push_back(c);
  yaml::RejectUnknownKeys(root, top, file, "");
  if (root["scenario"]) ParseScenario(root["scenario"], file, &config.scenario);
  if (root["plant"]) {
    if (!root["plant"].IsMap()) throw InputError(file, "plant", "expected a mapping");
    try {
      config.plant = ParsePlantParameters(YAML::Dump(root["plant"]), file);
    } catch (const InputError& e) {
      throw InputError(file, "plant." + e.field(), e.problem());
    }
  }
  if (root["tuning"]) ParseTuning(root["tuning"], file, &config.tuning);
  if (root["claims"]) ParseClaims(root["claims"], file, &config.claims);
  if (root["simulation"]) {
    ParseSimulation(root["simulation"], file, config.scenario.ts, &config.integration);
  }
  if (root["uncertainty"]) {
    ParseUncertainty(root["uncertainty"], file, &config.uncertainty);
  }
  if (root["controllers"]) {
    config.controllers =
        ParseControllerList(root["controllers"], file, /*cascades_only=*/true);
  }
  for (const std::string& name : RegisteredControllers()) {
    if (root[name]) {
      config.sections.insert_or_assign(
          name, ParseSection(root[name], file, DefaultSettings(name)));
    }
  }
  const auto links = static_cast<std::size_t>(config.plant.num_links());
  if (config.scenario.initial_deg.size() != links) {
    throw InputError(file, "scenario.initial_deg",
                     "expected " + std::to_string(links) +
                         " angles (one per link of the plant), got " +
                         std::to_string(config.scenario.initial_deg.size()));
  }
  CheckComputeTimes(config, file);
  if (root["held_out"]) ParseHeldOut(root["held_out"], file, &config);
  if (HeldOutScenarioOf(config).initial_deg.size() != links) {
    throw InputError(
        file, "held_out.initial_deg",
        "expected " + std::to_string(links) + " angles (one per link of the plant)");
  }
  return config;
}

}  // namespace

void CheckComputeTimes(const StudyConfig& config, const std::string& file) {
  if (config.integration.compute.mode != ComputeMode::kModel) return;
  for (const std::string& name : config.controllers) {
    try {
      config.integration.compute.TimeOf(name);
    } catch (const std::invalid_argument&) {
      throw InputError(file, "simulation.compute_time",
                       "no time for controller " + name + " and no default");
    }
  }
}

std::vector<std::string> PaperControllers() {
  return {"pid_pid", "lqg_lqg", "fbl_lqg", "ampc_lqg", "mpc_lqg"};
}

namespace {

// `v` rounded to 9 significant digits (derived schedule values: 0.75·0.2 → 0.15).
double Tidy(double v) {
  if (v == 0.0 || !std::isfinite(v)) return v;
  const double scale =
      std::pow(10.0, 8 - static_cast<int>(std::floor(std::log10(std::abs(v)))));
  return std::round(v * scale) / scale;
}

}  // namespace

Scenario HeldOutScenarioOf(const StudyConfig& config) {
  const Scenario& s = config.scenario;
  const HeldOutSettings& h = config.held_out;
  Scenario o = s;
  const double t = s.duration;
  double a = 0.0, p = 0.0;
  for (const auto& [time, x] : s.reference.points) a = std::max(a, std::abs(x));
  for (const auto& [time, kg] : s.payload.points) p = std::max(p, kg);
  o.duration = h.duration.value_or(Tidy(0.75 * t));
  if (h.ts) o.ts = *h.ts;
  if (h.plant) o.plant = *h.plant;
  if (h.torque_limit) o.torque_limit = *h.torque_limit;
  if (h.noise) o.noise = *h.noise;
  o.reference = h.reference.value_or(HeldSchedule{{{0, 0},
                                                   {Tidy(t / 40), Tidy(-a / 2)},
                                                   {Tidy(0.225 * t), Tidy(1.5 * a)},
                                                   {Tidy(0.55 * t), 0}}});
  o.payload = h.payload.value_or(HeldSchedule{
      {{0, 0}, {Tidy(0.4 * t), Tidy(0.75 * p)}, {Tidy(0.475 * t), Tidy(0.25 * p)}}});
  if (h.initial_deg) {
    o.initial_deg = *h.initial_deg;
  } else if (!o.initial_deg.empty()) {
    o.initial_deg[0] = Tidy(1.5 * o.initial_deg[0]);
  }
  return o;
}

ControllerSettings StudyConfig::Settings(const std::string& name) const {
  const auto it = sections.find(name);
  return it != sections.end() ? it->second : DefaultSettings(name);
}

bool StudyConfig::operator==(const StudyConfig& other) const {
  if (!(scenario == other.scenario && plant == other.plant &&
        controllers == other.controllers && tuning == other.tuning &&
        integration == other.integration && claims == other.claims &&
        uncertainty == other.uncertainty &&
        HeldOutScenarioOf(*this) == HeldOutScenarioOf(other) &&
        held_out.seeds == other.held_out.seeds)) {
    return false;
  }
  std::vector<std::string> names = controllers;
  for (const auto& [name, s] : sections) names.push_back(name);
  for (const auto& [name, s] : other.sections) names.push_back(name);
  for (const std::string& name : names) {
    if (!(Settings(name) == other.Settings(name))) return false;
  }
  return true;
}

std::string ControllerSettingsYaml(const ControllerSettings& settings, int indent) {
  std::string out;
  EmitLevel(settings, "", indent, &out);
  return out;
}

std::string StudyConfigYaml(const StudyConfig& c) {
  const Scenario& s = c.scenario;
  const auto pairs = [](const HeldSchedule& h) {
    std::string t = "[";
    for (std::size_t i = 0; i < h.points.size(); ++i) {
      t += (i ? ", " : "") + NumberListText({h.points[i].first, h.points[i].second});
    }
    return t + "]";
  };
  // The fields of a scenario, as `scenario:` and `held_out:` hold them.
  const auto scenario_fields = [&](const Scenario& sc) {
    return "  duration: " + NumberText(sc.duration) + "\n  ts: " + NumberText(sc.ts) +
           "\n  plant: " + sc.plant +
           "\n  initial_deg: " + NumberListText(sc.initial_deg) +
           "\n  reference: " + pairs(sc.reference) + "\n  payload: " + pairs(sc.payload) +
           "\n  noise: {seed: " + std::to_string(sc.noise.seed) +
           ", sigma_x: " + NumberText(sc.noise.sigma_x) +
           ", sigma_theta: " + NumberText(sc.noise.sigma_theta) +
           "}\n  torque_limit: " + NumberText(sc.torque_limit) + "\n";
  };
  const auto seed_list = [](const std::vector<std::uint64_t>& seeds) {
    std::string l = "[";
    for (std::size_t i = 0; i < seeds.size(); ++i) {
      l += (i ? ", " : "") + std::to_string(seeds[i]);
    }
    return l + "]";
  };
  std::string out = "scenario:\n" + scenario_fields(s);
  out += "plant:\n";
  std::istringstream plant(PlantParametersYaml(c.plant));
  for (std::string line; std::getline(plant, line);) out += "  " + line + "\n";
  const TuningSettings& t = c.tuning;
  out += "tuning:\n";
  out += "  plant: " + t.plant + "\n";
  out += "  budget: " + std::to_string(t.budget) + "\n";
  out += "  global: " + t.global + "\n";
  out += "  local: " + t.local + "\n";
  out += "  global_share: " + NumberText(t.global_share) + "\n";
  out += "  seeds: " + seed_list(t.seeds) + "\n";
  out += "  payloads: [";
  for (std::size_t i = 0; i < t.payloads.size(); ++i)
    out += (i ? ", " : "") + pairs(t.payloads[i]);
  out += "]\n";
  out += "  robust: " + t.robust + "\n";
  out += "  w_theta: " + NumberText(t.w_theta) + "\n";
  out += "  w_u: " + NumberText(t.w_u) + "\n";
  out += "  fall_penalty: " + NumberText(t.fall_penalty) + "\n";
  out += "  seed: " + std::to_string(t.seed) + "\n";
  out += "  budget_per_parameter: " + std::to_string(t.budget_per_parameter) + "\n";
  out += "  restarts: " + std::to_string(t.restarts) + "\n";
  out += "  restart_margin: " + NumberText(t.restart_margin) + "\n";
  out += "  bound_tolerance: " + NumberText(t.bound_tolerance) + "\n";
  out += "  widen: " + NumberText(t.widen) + "\n";
  out += "  evaluation_seeds: " + seed_list(t.evaluation_seeds) + "\n";
  const Scenario h = HeldOutScenarioOf(c);
  out += "held_out:\n" + scenario_fields(h);
  out += "  seeds: " + seed_list(c.held_out.seeds) + "\n";
  const ClaimMargins& cm = c.claims.margins;
  out += "claims:\n  margins: {iae_x: " + NumberText(cm.iae_x) +
         ", ise_x: " + NumberText(cm.ise_x) +
         ", payload_iae_x: " + NumberText(cm.payload_iae_x) +
         ", isci: " + NumberText(cm.isci) + "}\n";
  out += "simulation:\n";
  out += std::string("  integrator: ") + ToString(c.integration.integrator) + "\n";
  out += "  dt: " + NumberText(c.integration.dt) + "\n";
  out += "  rtol: " + NumberText(c.integration.rtol) + "\n";
  out += std::string("  compute: ") + ToString(c.integration.compute.mode) + "\n";
  if (c.integration.compute.mode == ComputeMode::kModel) {
    out += "  compute_time: {";
    bool first = true;
    for (const auto& [name, t] : c.integration.compute.times) {
      out += (first ? "" : ", ") + name + ": " + NumberText(t);
      first = false;
    }
    out += "}\n";
  }
  out += "uncertainty:\n";
  out += "  plant: " + PlantSpreadYaml(c.uncertainty.plant) + "\n";
  out += "controllers: [";
  for (std::size_t i = 0; i < c.controllers.size(); ++i) {
    out += (i ? ", " : "") + c.controllers[i];
  }
  out += "]\n";
  std::vector<std::string> names = c.controllers;
  for (const auto& [name, settings] : c.sections) {
    if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
  }
  for (const std::string& name : names) {
    out += name + ":\n" + ControllerSettingsYaml(c.Settings(name), 2);
  }
  return out;
}

StudyConfig ParseStudyConfig(const std::string& yaml_text, const std::string& origin) {
  const YAML::Node root = yaml::LoadText(yaml_text, origin);
  return FromNode(root, origin);
}

StudyConfig LoadStudyConfig(const std::filesystem::path& path) {
  return FromNode(yaml::LoadFile(path.string()), path.string());
}

ControllerSettings ParseControllerSection(const std::string& yaml_text,
                                          const std::string& file,
                                          const std::string& name) {
  const YAML::Node node =
      yaml_text.empty() ? YAML::Node() : yaml::LoadText(yaml_text, file);
  return ParseSection(node, file, DefaultSettings(name));
}

}  // namespace ampc
