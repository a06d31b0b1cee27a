#include "ampc/studies/sweeps/system_sweep.h"

#include <algorithm>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

#include "ampc/common/csv.h"
#include "ampc/common/input_error.h"
#include "ampc/common/input_file.h"
#include "ampc/common/number_text.h"
#include "ampc/common/yaml_fields_internal.h"
#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/interrupt.h"
#include "ampc/studies/report/claims.h"
#include "ampc/studies/sweeps/yaml_key_path_internal.h"

namespace ampc {

namespace system_sweep_internal {

using Json = nlohmann::ordered_json;

std::string YamlText(const YAML::Node& node) {
  YAML::Emitter out;
  out << node;
  return out.c_str();
}

using sweep_internal::CellValues;
using sweep_internal::IndexOf;
using sweep_internal::SetAt;

std::string CellYaml(const SystemSweepSpec& spec, std::size_t cell) {
  YAML::Node root = YAML::Load(spec.base_yaml);
  for (const auto& [key, text] : CellValues(spec.grid, cell)) {
    SetAt(root, key, YAML::Load(text), sweep_internal::MissingKeys::kAdd);
  }
  return YamlText(root);
}

// A uniform number in [0, 1) from (seed, draw, i) (splitmix64: the same on every
// platform).
double Uniform(std::uint64_t seed, std::uint64_t draw, std::uint64_t i) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull ^ (draw + 1) * 0xBF58476D1CE4E5B9ull ^
                    (i + 1) * 0x94D049BB133111EBull;
  for (int k = 0; k < 2; ++k) {
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
  }
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

YAML::Node BaseNode(const YAML::Node& root, const std::string& file,
                    const std::filesystem::path& folder) {
  if (!root["base"]) {  // inline: the sweep file is the study, its own keys apart
    YAML::Node base(YAML::NodeType::Map);
    for (const auto& kv : root) {
      const std::string key = kv.first.as<std::string>();
      if (key == "grid" || key == "monte_carlo") continue;
      base[key] = YAML::Clone(kv.second);
    }
    return base;
  }
  const YAML::Node& node = root["base"];
  if (node.IsMap()) return YAML::Clone(node);
  const std::string name =
      yaml::As<std::string>(node, file, "base", "a study file or mapping");
  const std::filesystem::path given(name);
  std::vector<std::filesystem::path> tried;
  if (given.is_relative() && !folder.empty()) tried.push_back(folder / given);
  tried.push_back(given);
  for (const std::filesystem::path& p : tried) {
    if (std::filesystem::is_regular_file(p)) return yaml::LoadFile(p.string());
  }
  throw InputError(file, "base", "no such file (" + name + ")");
}

const std::vector<std::string>& MetricColumns() {
  static const std::vector<std::string> c = {
      "iae_total",           "isci",    "failed",   "failed_at", "diverged", "peak_u",
      "saturation_fraction", "samples", "fallbacks"};
  return c;
}

// summary.json: per controller, overall and per cell, the runs, failures, errors and
// the statistics of iae_total, isci and peak_u over the runs that completed.
std::string Summary(const SystemSweepSpec& spec, const std::vector<std::string>& rows) {
  struct Tally {
    std::size_t runs = 0, failures = 0, errors = 0;
    std::map<std::string, std::vector<double>> metrics;
  };
  const std::vector<std::string> columns = SystemSweepColumns(spec);
  const auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(columns.begin(), columns.end(), name) -
                                    columns.begin());
  };
  const std::vector<std::string> summarized = {"iae_total", "isci", "peak_u"};
  const std::size_t c_controller = spec.grid.size() + 2;
  std::map<std::string, Tally> overall;
  std::map<std::pair<std::size_t, std::string>, Tally> cells;
  for (const std::string& line : rows) {
    const std::vector<std::string> f = SplitCsvLine(line);
    const std::size_t job = std::stoul(f[0]);
    const std::size_t cell = job / spec.draws();
    const std::string& name = f[c_controller];
    for (Tally* t : {&overall[name], &cells[{cell, name}]}) {
      ++t->runs;
      if (!f[column("error")].empty()) {
        ++t->errors;
        continue;
      }
      if (f[column("failed")] == "true") {
        ++t->failures;
        continue;
      }
      for (const std::string& m : summarized) {
        if (const auto v = ParseFiniteNumber(f[column(m)])) t->metrics[m].push_back(*v);
      }
    }
  }
  const auto tally_json = [&](const Tally& t) {
    Json j;
    j["runs"] = t.runs;
    j["failures"] = t.failures;
    j["errors"] = t.errors;
    j["failure_rate"] = t.runs > 0 ? Json(static_cast<double>(t.failures + t.errors) /
                                          static_cast<double>(t.runs))
                                   : Json(nullptr);
    j["metrics"] = sweep_internal::MetricStatsJson(t.metrics, summarized);
    return j;
  };
  std::vector<std::string> names;
  for (const ControllerSettings& s : spec.base.controllers) names.push_back(s.name());
  Json root;
  root["source"] = "results.csv";
  root["plant"] = spec.base.plant_name;
  root["jobs"] = spec.cells() * spec.draws();
  root["draws"] = spec.draws();
  root["controllers"] = names;
  root["grid"] = sweep_internal::GridJson(spec.grid);
  root["definitions"] =
      "failure_rate: share of the runs that the plant's failure predicate ended or that "
      "diverged or threw (their error in results.csv); metrics: mean, standard deviation "
      "and 95 % confidence interval (Student t) over the runs that completed";
  Json per = Json::object();
  for (const std::string& name : names) per[name] = tally_json(overall[name]);
  root["overall"] = per;
  Json cell_list = Json::array();
  for (std::size_t cell = 0; cell < spec.cells(); ++cell) {
    Json c;
    c["values"] = sweep_internal::CellValuesJson(spec.grid, cell);
    Json ctl = Json::object();
    for (const std::string& name : names) ctl[name] = tally_json(cells[{cell, name}]);
    c["controllers"] = ctl;
    cell_list.push_back(c);
  }
  root["cells"] = cell_list;
  return root.dump(1) + "\n";
}

std::string SpecYaml(const SystemSweepSpec& spec) {
  std::string out = "base:\n";
  std::istringstream base(spec.base_yaml);
  for (std::string line; std::getline(base, line);) out += "  " + line + "\n";
  if (!spec.grid.empty()) {
    out += "grid:\n";
    for (const SweepAxis& a : spec.grid) {
      std::string values;
      for (const std::string& v : a.values) values += (values.empty() ? "" : ", ") + v;
      out += "  " + a.key + ": [" + values + "]\n";
    }
  }
  const SystemMonteCarlo& mc = spec.monte_carlo;
  if (mc.draws > 0) {
    out += "monte_carlo:\n  draws: " + std::to_string(mc.draws) +
           "\n  seed: " + std::to_string(mc.seed) +
           "\n  noise_seeds: " + (mc.noise_seeds ? "true" : "false") + "\n  plant: {";
    for (std::size_t i = 0; i < mc.plant.size(); ++i) {
      out += (i ? ", " : "") + mc.plant[i].first + ": " + NumberText(mc.plant[i].second);
    }
    out += "}\n";
  }
  return out;
}

}  // namespace system_sweep_internal

namespace ssi = system_sweep_internal;

std::size_t SystemSweepSpec::cells() const { return sweep_internal::SweepCells(grid); }

std::size_t SystemSweepSpec::draws() const {
  return monte_carlo.draws > 0 ? static_cast<std::size_t>(monte_carlo.draws) : 1;
}

bool IsSystemSweepFile(const std::filesystem::path& path) {
  try {
    const YAML::Node root = yaml::LoadFile(path.string());
    if (!root.IsMap()) return false;
    const auto any_plant = [](const YAML::Node& n) {
      return n.IsMap() && n["plant"] && n["plant"].IsMap() && n["plant"]["model"];
    };
    if (any_plant(root)) return true;
    if (root["base"] && root["base"].IsMap()) return any_plant(root["base"]);
    if (root["base"] && root["base"].IsScalar()) {
      std::filesystem::path base(root["base"].Scalar());
      if (base.is_relative()) {
        const std::filesystem::path near = path.parent_path() / base;
        if (std::filesystem::is_regular_file(near)) base = near;
      }
      return IsSystemFile(base);
    }
  } catch (const std::exception&) {
  }
  return false;
}

SystemSweepSpec ParseSystemSweepSpec(const std::string& text, const std::string& origin,
                                     const std::filesystem::path& folder,
                                     const std::string& plant) {
  const YAML::Node root = yaml::LoadText(text, origin);
  if (!root.IsMap()) throw InputError(origin, "", "expected a mapping");
  if (!root["grid"] && !root["monte_carlo"]) {
    throw InputError(origin, "", "a sweep needs a grid, a monte_carlo section, or both");
  }
  SystemSweepSpec spec;
  spec.source = origin;
  YAML::Node base = ssi::BaseNode(root, origin, folder);
  if (root["base"]) {
    yaml::RejectUnknownKeys(root, {"base", "controllers", "grid", "monte_carlo"}, origin,
                            "");
    if (root["controllers"]) base["controllers"] = YAML::Clone(root["controllers"]);
  }
  spec.base = ParseSystemStudyConfig(ssi::YamlText(base), origin, plant);
  // Every plant parameter and every field of every section written out, so that a grid
  // key reaches any of them (a list's items by index).
  spec.base_yaml = SystemStudyConfigYaml(spec.base);
  base = YAML::Load(spec.base_yaml);
  if (const YAML::Node g = root["grid"]) {
    spec.grid = sweep_internal::ParseGrid(
        g, origin, base, sweep_internal::MissingKeys::kAdd,
        "no such key path in the study (map keys and list indices joined by '.')");
  }
  if (const YAML::Node m = root["monte_carlo"]) {
    SystemMonteCarlo& mc = spec.monte_carlo;
    sweep_internal::ParseDraws(m, origin, &mc);
    if (const YAML::Node p = m["plant"]) {
      if (!p.IsMap()) {
        throw InputError(origin, "monte_carlo.plant",
                         "expected a mapping of plant parameters to relative spreads");
      }
      for (const auto& kv : p) {
        const std::string name = kv.first.as<std::string>();
        const std::string field = "monte_carlo.plant." + name;
        if (spec.base.plant->ParameterIndex(name) < 0) {
          std::string known;
          for (const PlantParameterSpec& s : spec.base.plant->parameters()) {
            known += (known.empty() ? "" : ", ") + s.name;
          }
          throw InputError(
              origin, field,
              "not a parameter of " + spec.base.plant_name + " (" + known + ")");
        }
        const double s = yaml::Number(kv.second, origin, field);
        if (!(s >= 0.0 && s < 1.0)) throw InputError(origin, field, "must be in [0, 1)");
        mc.plant.emplace_back(name, s);
      }
    }
  }
  sweep_internal::CheckSweepRuns(spec.cells(), spec.draws(), spec.base.controllers.size(),
                                 origin);
  for (std::size_t cell = 0; cell < spec.cells(); ++cell) {  // every cell, before any run
    ThrowIfInterrupted();
    try {
      ParseSystemStudyConfig(ssi::CellYaml(spec, cell), origin);
    } catch (const InputError& e) {
      std::string at;
      for (const auto& [k, v] : ssi::CellValues(spec.grid, cell)) {
        at += (at.empty() ? "" : ", ") + k + " = " + v;
      }
      throw InputError(
          origin, "grid",
          "the cell " + at + " is not a valid study: " + e.field() + ": " + e.problem());
    }
  }
  return spec;
}

SystemSweepSpec LoadSystemSweepSpec(const std::filesystem::path& path,
                                    const std::string& plant) {
  return ParseSystemSweepSpec(ReadInputFile(path), path.string(), path.parent_path(),
                              plant);
}

std::vector<std::string> SystemSweepColumns(const SystemSweepSpec& spec) {
  std::vector<std::string> c = {"job"};
  for (const SweepAxis& a : spec.grid) c.push_back(a.key);
  c.push_back("draw");
  c.push_back("controller");
  for (const std::string& m : ssi::MetricColumns()) c.push_back(m);
  for (const char* kind : {"iae.", "ise.", "mae."}) {
    for (const SignalSpec& y : spec.base.plant->outputs()) c.push_back(kind + y.name);
  }
  for (const auto& [name, s] : spec.monte_carlo.plant) c.push_back("drawn." + name);
  c.push_back("noise_seed");
  c.push_back("error");
  return c;
}

Eigen::VectorXd SystemDraw(const SystemSweepSpec& spec, const Plant& plant,
                           const Eigen::VectorXd& nominal, std::size_t draw) {
  Eigen::VectorXd p = nominal;
  if (spec.monte_carlo.draws == 0) return p;
  for (const auto& [name, s] : spec.monte_carlo.plant) {
    const int i = plant.ParameterIndex(name);
    const double u =
        ssi::Uniform(spec.monte_carlo.seed, draw, static_cast<std::uint64_t>(i));
    p(i) *= 1.0 + s * (2.0 * u - 1.0);
  }
  return p;
}

std::string SystemSweepRow(const SystemSweepSpec& spec, std::size_t run) {
  const std::size_t nc = spec.base.controllers.size();
  const std::size_t index = run / nc;
  const std::size_t cell = index / spec.draws(), draw = index % spec.draws();
  const std::string name = spec.base.controllers[run % nc].name();
  std::vector<std::string> f = {std::to_string(index)};
  for (const auto& [key, value] : ssi::CellValues(spec.grid, cell)) f.push_back(value);
  f.push_back(std::to_string(draw));
  f.push_back(name);
  const std::size_t ny = static_cast<std::size_t>(spec.base.plant->ny());
  std::vector<std::string> metrics(ssi::MetricColumns().size() + 3 * ny);
  std::vector<std::string> drawn(spec.monte_carlo.plant.size());
  std::uint64_t noise_seed = spec.base.scenario.seed;
  std::string error;
  try {
    SystemStudyConfig config =
        ParseSystemStudyConfig(ssi::CellYaml(spec, cell), spec.source);
    if (spec.monte_carlo.draws > 0 && spec.monte_carlo.noise_seeds) {
      config.scenario.seed += draw;
    }
    noise_seed = config.scenario.seed;
    const Eigen::VectorXd p = SystemDraw(spec, *config.plant, config.parameters, draw);
    for (std::size_t k = 0; k < drawn.size(); ++k) {
      drawn[k] =
          NumberText(p(config.plant->ParameterIndex(spec.monte_carlo.plant[k].first)));
    }
    const ControllerSettings& settings = config.controllers[run % nc];
    const std::unique_ptr<SystemController> controller =
        settings.BuildSystem(MakeSystemContext(config));
    const SystemMetrics m =
        RunSystemLoop(*config.plant, p, config.scenario, *controller).metrics;
    const auto opt = [](const std::optional<double>& v) {
      return v ? NumberText(*v) : std::string();
    };
    metrics = {NumberText(m.iae_total),           NumberText(m.isci),
               m.failed ? "true" : "false",       opt(m.failed_at),
               m.diverged ? "true" : "false",     NumberText(m.peak_u),
               NumberText(m.saturation_fraction), std::to_string(m.samples),
               std::to_string(m.fallbacks)};
    for (const std::vector<double>* v : {&m.iae, &m.ise, &m.mae}) {
      for (std::size_t k = 0; k < ny; ++k) {
        metrics.push_back(k < v->size() ? NumberText((*v)[k]) : std::string());
      }
    }
    if (m.diverged) error = "the simulation diverged: " + m.divergence;
    if (!m.error.empty()) error = m.error;
  } catch (const std::exception& e) {
    error = e.what();
  }
  for (std::string& m : metrics) f.push_back(std::move(m));
  for (std::string& d : drawn) f.push_back(std::move(d));
  f.push_back(std::to_string(noise_seed));
  f.push_back(error);
  return CsvLine(f);
}

SweepTable SystemSweepTable(const SystemSweepSpec& spec) {
  SweepTable t;
  t.columns = SystemSweepColumns(spec);
  t.spec_yaml = ssi::SpecYaml(spec);
  t.runs = spec.runs();
  t.row = [&spec](std::size_t run) { return SystemSweepRow(spec, run); };
  t.run_of = [&spec, n = t.columns.size()](
                 const std::vector<std::string>& f) -> std::optional<std::size_t> {
    if (f.size() != n) return std::nullopt;
    const std::optional<std::size_t> job = ssi::IndexOf(f[0]);
    const std::size_t nc = spec.base.controllers.size();
    if (!job || *job >= spec.cells() * spec.draws()) return std::nullopt;
    for (std::size_t c = 0; c < nc; ++c) {
      if (spec.base.controllers[c].name() == f[spec.grid.size() + 2])
        return *job * nc + c;
    }
    return std::nullopt;
  };
  t.summary = [&spec](const std::vector<std::string>& rows) {
    return ssi::Summary(spec, rows);
  };
  return t;  // no figures: scripts/plot_sweep.py draws the robot's columns
}

}  // namespace ampc
