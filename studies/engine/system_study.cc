#include "ampc/studies/engine/system_study.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include <nlohmann/json.hpp>

#include "ampc/common/csv.h"
#include "ampc/common/input_error.h"
#include "ampc/common/number_text.h"
#include "ampc/common/yaml_fields_internal.h"
#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/controller_list_internal.h"
#include "ampc/studies/engine/interrupt.h"
#include "ampc/studies/engine/output_file.h"
#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/engine/study_output.h"
#include "ampc/studies/report/claims.h"
#include "ampc/studies/sweeps/job_runner.h"

namespace ampc {
namespace {

using Json = nlohmann::ordered_json;
using yaml::Number;

// --- Reading ------------------------------------------------------------------------

// A schedule: [[t, v], ...] (held) or {points: [[t, v], ...], linear: bool}.
SignalSchedule ParseSchedule(const YAML::Node& node, const std::string& file,
                             const std::string& field) {
  SignalSchedule s;
  if (node.IsMap()) {
    yaml::RejectUnknownKeys(node, {"points", "linear"}, file, field);
    s.points =
        yaml::Pairs(yaml::Required(node, "points", file, field), file, field + ".points");
    if (node["linear"]) {
      s.linear = yaml::As<bool>(node["linear"], file, field + ".linear", "true or false");
    }
  } else {
    s.points = yaml::Pairs(node, file, field);
  }
  return s;
}

// A map NAME → number at `field`, in file order.
std::vector<std::pair<std::string, double>> NumberMap(const YAML::Node& node,
                                                      const std::string& file,
                                                      const std::string& field) {
  if (!node.IsMap()) throw InputError(file, field, "expected a mapping NAME: value");
  std::vector<std::pair<std::string, double>> out;
  for (const auto& kv : node) {
    const std::string name = kv.first.as<std::string>();
    out.emplace_back(name, Number(kv.second, file, field + "." + name));
  }
  return out;
}

// A map NAME → schedule at `field`, in file order.
std::vector<std::pair<std::string, SignalSchedule>> ScheduleMap(
    const YAML::Node& node, const std::string& file, const std::string& field) {
  if (!node.IsMap()) throw InputError(file, field, "expected a mapping NAME: schedule");
  std::vector<std::pair<std::string, SignalSchedule>> out;
  for (const auto& kv : node) {
    const std::string name = kv.first.as<std::string>();
    out.emplace_back(name, ParseSchedule(kv.second, file, field + "." + name));
  }
  return out;
}

void ParseSystemScenario(const YAML::Node& node, const std::string& file,
                         const Plant& plant, SystemScenario* s) {
  if (!node.IsMap()) throw InputError(file, "scenario", "expected a mapping");
  yaml::RejectUnknownKeys(node,
                          {"duration", "ts", "references", "events", "noise", "initial",
                           "disturbances", "seed", "integration"},
                          file, "scenario");
  if (node["duration"]) s->duration = Number(node["duration"], file, "scenario.duration");
  if (node["ts"]) s->ts = Number(node["ts"], file, "scenario.ts");
  if (node["references"]) {
    s->references = ScheduleMap(node["references"], file, "scenario.references");
  }
  if (node["events"]) {
    const YAML::Node& list = node["events"];
    if (!list.IsSequence()) {
      throw InputError(file, "scenario.events",
                       "expected a list of [t, PARAMETER, value]");
    }
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string field = "scenario.events[" + std::to_string(i) + "]";
      const YAML::Node& e = list[i];
      if (!e.IsSequence() || e.size() != 3) {
        throw InputError(file, field, "expected [t, PARAMETER, value]");
      }
      ParameterEvent event;
      event.t = Number(e[0], file, field);
      event.parameter = yaml::As<std::string>(e[1], file, field, "a parameter name");
      event.value = Number(e[2], file, field);
      s->events.push_back(event);
    }
  }
  if (node["noise"]) s->noise = NumberMap(node["noise"], file, "scenario.noise");
  if (node["initial"]) s->initial = NumberMap(node["initial"], file, "scenario.initial");
  if (node["disturbances"]) {
    s->disturbances = ScheduleMap(node["disturbances"], file, "scenario.disturbances");
  }
  if (node["seed"]) {
    s->seed = yaml::As<std::uint64_t>(node["seed"], file, "scenario.seed",
                                      "a non-negative integer");
  }
  if (node["integration"]) {
    const YAML::Node& n = node["integration"];
    if (!n.IsMap()) throw InputError(file, "scenario.integration", "expected a mapping");
    yaml::RejectUnknownKeys(n, {"dt"}, file, "scenario.integration");
    if (n["dt"]) s->integration.dt = Number(n["dt"], file, "scenario.integration.dt");
  }
  try {
    s->Validate(plant);
  } catch (const ScenarioFieldError& e) {
    throw InputError(file, e.field(), e.problem());
  } catch (const std::invalid_argument& e) {
    throw InputError(file, "scenario", e.what());
  }
}

// `plant:`: the row, its fidelity and the parameters set. With `plant_override` the row
// is that one; the file's fidelity and parameters are kept where the new row has them.
void ParsePlantSection(const YAML::Node& node, const std::string& file,
                       const std::string& plant_override, SystemStudyConfig* c) {
  if (!node.IsMap()) {
    throw InputError(file, "plant", "expected a mapping {model: NAME, PARAMETER: value}");
  }
  std::string model;
  if (node["model"])
    model = yaml::As<std::string>(node["model"], file, "plant.model", "a plant name");
  std::string fidelity;
  if (node["fidelity"]) {
    fidelity = yaml::As<std::string>(node["fidelity"], file, "plant.fidelity", "a word");
  }
  std::vector<std::pair<std::string, double>> values;
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    if (key == "model" || key == "fidelity") continue;
    values.emplace_back(key, Number(kv.second, file, "plant." + key));
  }
  if (!plant_override.empty()) {
    model = plant_override;
    const auto row = FindPlant(model);
    if (row && std::find(row->fidelities.begin(), row->fidelities.end(), fidelity) ==
                   row->fidelities.end()) {
      fidelity.clear();
    }
  }
  if (model.empty())
    throw InputError(file, "plant.model", "missing (a row of `ampc plants`)");
  const std::string field = plant_override.empty() ? "plant.model" : "--plant";
  try {
    c->plant = GetPlant(model, fidelity, field);
  } catch (const InputError& e) {
    throw InputError(plant_override.empty() ? file : "", e.field(), e.problem());
  }
  if (!plant_override.empty()) {
    // The file's values that the new row does not have (or not validly) are dropped.
    std::vector<std::pair<std::string, double>> kept;
    for (const auto& v : values) {
      try {
        PlantParametersFrom(*c->plant, {v}, file, "plant");
        kept.push_back(v);
      } catch (const InputError&) {
      }
    }
    values = kept;
  }
  c->plant_name = model;
  c->fidelity = fidelity;
  c->parameter_values = values;
  c->parameters = PlantParametersFrom(*c->plant, values, file, "plant");
}

std::vector<std::uint64_t> ParseSeeds(const YAML::Node& s, const std::string& file) {
  if (!s.IsSequence() || s.size() == 0) {
    throw InputError(file, "seeds", "expected a non-empty list of noise seeds");
  }
  std::vector<std::uint64_t> seeds;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto seed =
        yaml::As<std::uint64_t>(s[i], file, "seeds", "non-negative integers");
    if (std::find(seeds.begin(), seeds.end(), seed) != seeds.end()) {
      throw InputError(file, "seeds", "seed " + std::to_string(seed) + " is repeated");
    }
    seeds.push_back(seed);
  }
  return seeds;
}

SystemStudyConfig FromSystemNode(const YAML::Node& root, const std::string& file,
                                 const std::string& plant_override) {
  if (!root.IsMap()) {
    throw InputError(file, "", "expected a mapping with plant, controllers and scenario");
  }
  std::vector<std::string> top = {"plant", "controllers", "scenario", "seeds"};
  for (const std::string& c : RegisteredControllers()) top.push_back(c);
  if (root["simulation"]) {
    // The robot study's section (computation charged as delay, the integrator) has no
    // counterpart in the loop of another plant yet: refused, not ignored.
    throw InputError(file, "simulation",
                     "not read by a study on any plant (computation is not charged "
                     "here; set the integration step in scenario.integration)");
  }
  yaml::RejectUnknownKeys(root, top, file, "");
  SystemStudyConfig c;
  c.source = file;
  if (!root["plant"]) {
    throw InputError(file, "plant", "missing (plant: {model: NAME, PARAMETER: value})");
  }
  ParsePlantSection(root["plant"], file, plant_override, &c);

  if (!root["controllers"]) {
    throw InputError(file, "controllers", "missing (a list of controller names)");
  }
  const std::vector<std::string> names = ParseControllerList(root["controllers"], file);
  for (const std::string& name : names) {
    c.controllers.push_back(ParseControllerSection(
        root[name] ? YAML::Dump(root[name]) : std::string(), file, name));
  }
  for (const std::string& name : RegisteredControllers()) {  // unlisted: still checked
    if (root[name] && std::find(names.begin(), names.end(), name) == names.end()) {
      ParseControllerSection(YAML::Dump(root[name]), file, name);
    }
  }

  if (root["scenario"]) {
    ParseSystemScenario(root["scenario"], file, *c.plant, &c.scenario);
  } else {
    try {
      c.scenario.Validate(*c.plant);
    } catch (const ScenarioFieldError& e) {
      throw InputError(file, e.field(), e.problem());
    }
  }
  c.seeds = root["seeds"] ? ParseSeeds(root["seeds"], file)
                          : std::vector<std::uint64_t>{c.scenario.seed};
  return c;
}

// --- Writing ------------------------------------------------------------------------

std::string Yq(const std::string& s) {  // a YAML double-quoted string
  std::string q = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') q += '\\';
    q += ch;
  }
  return q + "\"";
}

std::string ScheduleYaml(const SignalSchedule& s) {
  std::string points = "[";
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    points += (i ? ", [" : "[") + RoundTripText(s.points[i].first) + ", " +
              RoundTripText(s.points[i].second) + "]";
  }
  points += "]";
  return s.linear ? "{points: " + points + ", linear: true}" : points;
}

std::string SystemStudyYaml(const SystemStudyConfig& c) {
  std::string out = "plant:\n  model: " + Yq(c.plant_name) + "\n";
  if (!c.fidelity.empty()) out += "  fidelity: " + Yq(c.fidelity) + "\n";
  const auto& specs = c.plant->parameters();
  for (std::size_t i = 0; i < specs.size(); ++i) {
    out += "  " + specs[i].name + ": " +
           RoundTripText(c.parameters(static_cast<Eigen::Index>(i))) + "\n";
  }
  out += "controllers: [";
  for (std::size_t i = 0; i < c.controllers.size(); ++i) {
    out += (i ? ", " : "") + c.controllers[i].name();
  }
  out += "]\n";
  for (const ControllerSettings& s : c.controllers) {
    out += s.name() + ":\n" + ControllerSettingsYaml(s, 2);
  }
  const SystemScenario& s = c.scenario;
  out += "scenario:\n  duration: " + RoundTripText(s.duration) +
         "\n  ts: " + RoundTripText(s.ts) + "\n";
  const auto schedules = [&](const char* key, const auto& list) {
    if (list.empty()) return;
    out += std::string("  ") + key + ":\n";
    for (const auto& [name, schedule] : list) {
      out += "    " + name + ": " + ScheduleYaml(schedule) + "\n";
    }
  };
  const auto numbers = [&](const char* key, const auto& list) {
    if (list.empty()) return;
    out += std::string("  ") + key + ":\n";
    for (const auto& [name, value] : list) {
      out += "    " + name + ": " + RoundTripText(value) + "\n";
    }
  };
  schedules("references", s.references);
  if (!s.events.empty()) {
    out += "  events:\n";
    for (const ParameterEvent& e : s.events) {
      out += "    - [" + RoundTripText(e.t) + ", " + e.parameter + ", " +
             RoundTripText(e.value) + "]\n";
    }
  }
  numbers("noise", s.noise);
  numbers("initial", s.initial);
  schedules("disturbances", s.disturbances);
  out += "  seed: " + std::to_string(s.seed) + "\n";
  out += "  integration: {dt: " + RoundTripText(s.integration.dt) + "}\n";
  out += "seeds: [";
  for (std::size_t i = 0; i < c.seeds.size(); ++i) {
    out += (i ? ", " : "") + std::to_string(c.seeds[i]);
  }
  return out + "]\n";
}

Json OptionalJson(const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); }

// Adds the fields of `m` to the object `*out`, in order.
void AddMetrics(const SystemMetrics& m, Json* out) {
  Json& j = *out;
  j["iae"] = m.iae;
  j["ise"] = m.ise;
  j["mae"] = m.mae;
  j["iae_total"] = m.iae_total;
  j["isci"] = m.isci;
  j["failed"] = m.failed;
  j["failed_at"] = OptionalJson(m.failed_at);
  j["failure"] = m.failure;
  j["diverged"] = m.diverged;
  j["diverged_at"] = OptionalJson(m.diverged_at);
  j["divergence"] = m.divergence;
  j["peak_u"] = m.peak_u;
  j["saturation_fraction"] = m.saturation_fraction;
  Json settling = Json::object();
  for (const auto& [key, v] : m.settling_s) settling[key] = OptionalJson(v);
  j["settling_s"] = settling;
  j["samples"] = m.samples;
  j["qp_steps"] = m.qp_steps;
  j["fallbacks"] = m.fallbacks;
  j["qp_time_median_us"] = m.qp_time_median_us;
  j["qp_time_p99_us"] = m.qp_time_p99_us;
  j["qp_time_max_us"] = m.qp_time_max_us;
  j["error"] = m.error;
}

Json Signals(const std::vector<SignalSpec>& specs) {
  Json list = Json::array();
  for (const SignalSpec& s : specs) list.push_back({{"name", s.name}, {"unit", s.unit}});
  return list;
}

std::string SystemMetricsJson(const SystemStudyResult& r) {
  const SystemStudyConfig& c = r.config;
  const Plant& plant = *c.plant;
  Json j;
  j["plant"] = c.plant_name;
  j["fidelity"] = c.fidelity;
  Json params = Json::object();
  for (std::size_t i = 0; i < plant.parameters().size(); ++i) {
    params[plant.parameters()[i].name] = c.parameters(static_cast<Eigen::Index>(i));
  }
  j["parameters"] = params;
  j["states"] = Signals(plant.states());
  j["inputs"] = Signals(plant.inputs());
  j["outputs"] = Signals(plant.outputs());
  Json scheduling = Json::array();
  for (const PlantParameterSpec& p : plant.parameters()) {
    if (p.steps) scheduling.push_back({{"name", p.name}, {"unit", p.unit}});
  }
  j["scheduling"] = scheduling;
  j["ts"] = c.scenario.ts;
  j["duration"] = c.scenario.duration;
  j["seeds"] = c.seeds;
  Json controllers = Json::object();
  for (const SystemControllerResult& cr : r.results) {
    Json runs = Json::array();
    for (std::size_t i = 0; i < cr.runs.size(); ++i) {
      Json run = Json::object();
      run["seed"] = c.seeds[i];
      AddMetrics(cr.runs[i].metrics, &run);
      runs.push_back(run);
    }
    controllers[cr.controller] = {{"label", ControllerLabel(cr.controller)},
                                  {"runs", runs}};
  }
  j["controllers"] = controllers;
  return j.dump(2) + "\n";
}

std::string TraceFileName(const std::string& controller, std::uint64_t seed) {
  return controller + "_seed" + std::to_string(seed) + ".csv";
}

std::string TraceCsv(const Plant& plant, const SystemRunResult& run) {
  std::vector<std::string> header = {"t"};
  for (const SignalSpec& s : plant.states()) header.push_back(s.name);
  for (const SignalSpec& s : plant.outputs()) header.push_back("y_" + s.name);
  for (const SignalSpec& s : plant.outputs()) header.push_back("y_meas_" + s.name);
  for (const SignalSpec& s : plant.outputs()) header.push_back("r_" + s.name);
  for (const SignalSpec& s : plant.inputs()) header.push_back("u_" + s.name);
  for (const PlantParameterSpec& p : plant.parameters()) {
    if (p.steps) header.push_back("p_" + p.name);
  }
  header.insert(header.end(), {"qp_time_us", "fallback"});
  std::string csv = CsvLine(header) + "\n";
  for (const SystemRow& row : run.rows) {
    std::vector<std::string> f = {RoundTripText(row.t)};
    for (const Eigen::VectorXd* v :
         {&row.x, &row.y, &row.y_meas, &row.r, &row.u, &row.scheduling}) {
      for (Eigen::Index i = 0; i < v->size(); ++i) f.push_back(RoundTripText((*v)(i)));
    }
    f.push_back(row.controller.has_qp ? RoundTripText(row.controller.qp_time_us) : "");
    f.push_back(row.controller.fallback ? "1" : "0");
    csv += CsvLine(f) + "\n";
  }
  return csv;
}

std::string Cell(double v) { return TableNumberText(v); }

std::string StatCell(const std::vector<double>& v) {
  if (v.empty()) return "–";
  if (v.size() == 1) return Cell(v.front());
  const SampleStats s = ComputeStats(v);
  return Cell(s.mean) + " ± " + Cell(s.ci_high - s.mean);
}

std::string ReportMarkdownOf(const SystemStudyResult& r,
                             const std::vector<std::string>& figures) {
  const SystemStudyConfig& c = r.config;
  const Plant& plant = *c.plant;
  const SystemScenario& s = c.scenario;
  std::ostringstream md;
  md << "# Study on the plant `" << c.plant_name << "`\n\n";
  if (const auto row = FindPlant(c.plant_name)) {
    if (!row->description.empty()) md << row->description << "\n\n";
    if (!row->source.empty()) md << "Source: " << row->source << "\n\n";
  }
  if (!c.fidelity.empty()) md << "Fidelity: " << c.fidelity << "\n\n";
  md << "## Plant parameters\n\n| parameter | value | unit | steps "
        "|\n|---|---|---|---|\n";
  for (std::size_t i = 0; i < plant.parameters().size(); ++i) {
    const PlantParameterSpec& p = plant.parameters()[i];
    md << "| " << p.name << " | "
       << NumberText(c.parameters(static_cast<Eigen::Index>(i))) << " | " << p.unit
       << " | " << (p.steps ? "yes" : "") << " |\n";
  }
  md << "\n## Scenario\n\n";
  md << "- duration " << NumberText(s.duration) << " s, sample time " << NumberText(s.ts)
     << " s, RK4 at dt = " << NumberText(s.integration.dt) << " s\n";
  for (const auto& [name, sch] : s.references) {
    md << "- reference " << name << (sch.linear ? " (piecewise linear)" : " (held)")
       << ": " << ScheduleYaml({sch.points, false}) << "\n";
  }
  for (const ParameterEvent& e : s.events) {
    md << "- at t = " << NumberText(e.t) << " s: " << e.parameter << " = "
       << NumberText(e.value) << "\n";
  }
  for (const auto& [name, sigma] : s.noise) {
    md << "- sensor noise on " << name << ": σ = " << NumberText(sigma) << "\n";
  }
  for (const auto& [name, v] : s.initial) {
    md << "- initial " << name << " = " << NumberText(v) << " (other states at the "
       << "equilibrium)\n";
  }
  for (const auto& [name, sch] : s.disturbances) {
    md << "- input disturbance on " << name << ": " << ScheduleYaml(sch) << "\n";
  }
  md << "- noise seeds: ";
  for (std::size_t i = 0; i < c.seeds.size(); ++i) md << (i ? ", " : "") << c.seeds[i];
  md << "\n\n## Results\n\n";
  if (c.seeds.size() > 1) {
    md << "Mean ± half-width of the 95 % confidence interval (Student t) over the "
       << c.seeds.size() << " seeds' runs that completed.\n\n";
  }
  md << "| controller";
  for (const SignalSpec& o : plant.outputs()) {
    md << " | IAE " << o.name << (o.unit.empty() ? "" : " (" + o.unit + "·s)");
  }
  // A cell's own bars escaped: the table has 1 + ny + 8 columns.
  md << " | IAE total | ISCI | peak \\|u − u_eq\\| | saturated | failed | QP median µs | "
        "QP p99 µs | QP max µs |\n|---";
  for (int i = 0; i < plant.ny() + 8; ++i) md << "|---";
  md << "|\n";
  std::vector<std::string> errors;
  for (const SystemControllerResult& cr : r.results) {
    std::vector<const SystemMetrics*> ok;
    for (std::size_t i = 0; i < cr.runs.size(); ++i) {
      const SystemMetrics& m = cr.runs[i].metrics;
      if (m.error.empty()) {
        ok.push_back(&m);
      } else {
        errors.push_back(cr.controller + ": " + m.error);
      }
    }
    const auto column = [&](const auto& get) {
      std::vector<double> v;
      for (const SystemMetrics* m : ok) v.push_back(get(*m));
      return StatCell(v);
    };
    md << "| " << ControllerLabel(cr.controller);
    for (std::size_t o = 0; o < static_cast<std::size_t>(plant.ny()); ++o) {
      md << " | " << column([o](const SystemMetrics& m) { return m.iae[o]; });
    }
    md << " | " << column([](const SystemMetrics& m) { return m.iae_total; });
    md << " | " << column([](const SystemMetrics& m) { return m.isci; });
    md << " | " << column([](const SystemMetrics& m) { return m.peak_u; });
    md << " | " << column([](const SystemMetrics& m) { return m.saturation_fraction; });
    std::string failed;
    std::size_t n_failed = 0;
    for (const SystemMetrics* m : ok) {
      if (m->failed || m->diverged) {
        ++n_failed;
        if (failed.empty()) {
          failed =
              (m->failed ? "at " + NumberText(*m->failed_at) + " s (" + m->failure + ")"
                         : "diverged at " + NumberText(*m->diverged_at) + " s");
        }
      }
    }
    if (n_failed == 0) {
      md << " | no";
    } else {
      md << " | " << n_failed << "/" << ok.size() << ": " << failed;
    }
    const bool qp = std::any_of(ok.begin(), ok.end(),
                                [](const SystemMetrics* m) { return m->qp_steps > 0; });
    if (qp) {
      md << " | " << column([](const SystemMetrics& m) { return m.qp_time_median_us; });
      md << " | " << column([](const SystemMetrics& m) { return m.qp_time_p99_us; });
      md << " | " << column([](const SystemMetrics& m) { return m.qp_time_max_us; });
    } else {
      md << " | – | – | –";
    }
    md << " |\n";
  }
  md << "\nIAE per output: Σ |r − y| Ts over the true output. IAE total: the sum over "
        "the "
        "outputs of IAE divided by the output's scale (its largest reference step or "
        "initial offset |r(0) − y(0)|, else its noise σ, else 1): the tuning figure, "
        "free of units. ISCI: Σ ‖u − u_eq‖² Ts. Saturated: share of samples with an "
        "applied input at one of its limits. Failed: runs stopped by the plant's failure "
        "predicate or a non-finite state or input (the metrics cover the samples "
        "before).\n";
  if (!errors.empty()) {
    md << "\n## Runs that failed\n\n";
    for (const std::string& e : errors) md << "- " << e << "\n";
  }
  if (!figures.empty()) {
    md << "\n## Figures\n\n";
    for (const std::string& f : figures) md << "![" << f << "](" << f << ")\n";
  }
  return md.str();
}

std::vector<std::string> SystemOutputNames() {
  return {"metrics.json", "config.yaml", "report.md", "traces", "figures"};
}

}  // namespace

SystemStudyConfig LoadSystemStudyConfig(const std::string& path) {
  return FromSystemNode(yaml::LoadFile(path), path, "");
}

SystemStudyConfig LoadSystemStudyConfig(const std::string& path,
                                        const std::string& plant_override) {
  return FromSystemNode(yaml::LoadFile(path), path, plant_override);
}

SystemStudyConfig ParseSystemStudyConfig(const std::string& text,
                                         const std::string& file) {
  return FromSystemNode(yaml::LoadText(text, file), file, "");
}

SystemStudyConfig ParseSystemStudyConfig(const std::string& text, const std::string& file,
                                         const std::string& plant_override) {
  return FromSystemNode(yaml::LoadText(text, file), file, plant_override);
}

SystemContext MakeSystemContext(const SystemStudyConfig& config) {
  SystemContext context;
  context.plant = config.plant;
  context.parameters = config.parameters;
  context.ts = config.scenario.ts;
  for (const PlantParameterSpec& p : config.plant->parameters()) {
    if (p.steps) context.scheduling_names.push_back(p.name);
  }
  try {
    std::tie(context.x_eq, context.u_eq) = config.plant->Equilibrium(config.parameters);
  } catch (const std::invalid_argument& e) {
    throw InputError("", "plant", std::string("no equilibrium: ") + e.what());
  }
  return context;
}

SystemStudyResult RunSystemStudy(const SystemStudyConfig& config, int threads) {
  SystemContext context;
  try {
    context = MakeSystemContext(config);
  } catch (const InputError& e) {
    throw InputError(config.source, e.field(), e.problem());
  }
  // Each design once before the runs: a design that fails stops the study here.
  for (const ControllerSettings& s : config.controllers) {
    try {
      s.BuildSystem(context);
    } catch (const DesignError&) {
      throw;
    } catch (const InputError& e) {
      if (!e.file().empty()) throw;
      throw InputError(config.source, e.field(), e.problem());
    }
  }
  const std::size_t n_seeds = config.seeds.size();
  const std::size_t jobs = config.controllers.size() * n_seeds;
  std::vector<SystemRunResult> runs =
      RunJobs<SystemRunResult>(jobs, threads, [&](std::size_t j) {
        const ControllerSettings& settings = config.controllers[j / n_seeds];
        const std::uint64_t seed = config.seeds[j % n_seeds];
        SystemScenario scenario = config.scenario;
        scenario.seed = seed;
        try {
          const std::unique_ptr<SystemController> controller =
              settings.BuildSystem(context);
          return RunSystemLoop(*config.plant, config.parameters, scenario, *controller);
        } catch (const std::exception& e) {
          SystemRunResult failed;
          failed.metrics.error = "noise seed " + std::to_string(seed) + ": " + e.what();
          for (const SignalSpec& o : config.plant->outputs()) {
            failed.metrics.outputs.push_back(o.name);
          }
          return failed;
        }
      });
  SystemStudyResult result;
  result.config = config;
  for (std::size_t i = 0; i < config.controllers.size(); ++i) {
    SystemControllerResult cr;
    cr.controller = config.controllers[i].name();
    for (std::size_t k = 0; k < n_seeds; ++k)
      cr.runs.push_back(std::move(runs[i * n_seeds + k]));
    result.results.push_back(std::move(cr));
  }
  return result;
}

std::string SystemStudyConfigYaml(const SystemStudyConfig& config) {
  return SystemStudyYaml(config);
}

void WriteSystemStudy(const SystemStudyResult& result, const std::string& out,
                      bool figures) {
  OutputFolder folder(out, SystemOutputNames());
  const std::filesystem::path& dir = folder.staging();
  const auto write = [](const std::filesystem::path& path, const std::string& text) {
    WriteFileAtomically(path, [&](std::ostream& o) { o << text; });
  };
  const SystemStudyConfig& c = result.config;
  for (const SystemControllerResult& cr : result.results) {
    for (std::size_t i = 0; i < cr.runs.size(); ++i) {
      write(dir / "traces" / TraceFileName(cr.controller, c.seeds[i]),
            TraceCsv(*c.plant, cr.runs[i]));
    }
  }
  write(dir / "metrics.json", SystemMetricsJson(result));
  write(dir / "config.yaml", SystemStudyYaml(c));
  std::vector<std::string> figure_files;
  if (figures) {
    std::vector<std::string> args = {dir.string()};
    for (const SystemControllerResult& cr : result.results) {
      args.push_back(cr.controller + "=" + ControllerLabel(cr.controller));
    }
    for (const std::string& line : RunFigureScript("plot_system.py", args)) {
      figure_files.push_back(std::filesystem::relative(line, dir).string());
    }
  }
  write(dir / "report.md", ReportMarkdownOf(result, figure_files));
  ThrowIfInterrupted();  // an interrupted run replaces nothing
  folder.Publish();
}

std::string SystemStudyMetricsJson(const SystemStudyResult& result) {
  return SystemMetricsJson(result);
}

std::vector<std::string> FailedSystemRuns(const SystemStudyResult& result) {
  std::vector<std::string> failed;
  for (const SystemControllerResult& cr : result.results) {
    for (const SystemRunResult& r : cr.runs) {
      if (!r.metrics.error.empty())
        failed.push_back(cr.controller + ": " + r.metrics.error);
    }
  }
  return failed;
}

}  // namespace ampc
