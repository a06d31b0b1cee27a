#include "ampc/studies/sweeps/sweep.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

#include "ampc/common/csv.h"
#include "ampc/common/input_error.h"
#include "ampc/common/input_file.h"
#include "ampc/common/number_text.h"
#include "ampc/common/yaml_fields_internal.h"
#include "ampc/studies/engine/interrupt.h"
#include "ampc/studies/engine/output_file.h"
#include "ampc/studies/engine/plant_uncertainty.h"
#include "ampc/studies/engine/study_engine.h"
#include "ampc/studies/engine/study_output.h"
#include "ampc/studies/report/report.h"
#include "ampc/studies/sweeps/yaml_key_path_internal.h"

namespace ampc {

namespace {

using Json = nlohmann::ordered_json;

// --- Key paths into the configuration's YAML ------------------------------------------

using sweep_internal::CellValues;
using sweep_internal::CheckSweepRuns;
using sweep_internal::IndexOf;
using sweep_internal::SetAt;
using sweep_internal::SweepCells;

// The configuration text of `base` with every (key, value) set.
std::string ConfigWith(const std::string& base_yaml,
                       const std::vector<std::pair<std::string, std::string>>& values) {
  YAML::Node root = YAML::Load(base_yaml);
  for (const auto& [key, text] : values) SetAt(root, key, YAML::Load(text));
  YAML::Emitter out;
  out << root;
  return out.c_str();
}

std::string Join(const std::vector<std::string>& items) {
  std::string s;
  for (const std::string& i : items) s += (s.empty() ? "" : ", ") + i;
  return s;
}

// --- Reading the sweep file -----------------------------------------------------------

StudyConfig LoadBase(const YAML::Node& node, const std::string& file,
                     const std::filesystem::path& folder) {
  if (node.IsMap()) {
    return ParseStudyConfig(YAML::Dump(node), file + " (base)");
  }
  const std::string name =
      yaml::As<std::string>(node, file, "base", "a study configuration file or mapping");
  const std::filesystem::path given(name);
  std::vector<std::filesystem::path> tried;
  if (given.is_relative() && !folder.empty()) tried.push_back(folder / given);
  tried.push_back(given);
  for (const std::filesystem::path& p : tried) {
    if (std::filesystem::is_regular_file(p)) return LoadStudyConfig(p);
  }
  std::string where;
  for (const std::filesystem::path& p : tried)
    where += (where.empty() ? "" : ", ") + p.string();
  throw InputError(file, "base", "no such file (tried " + where + ")");
}

MonteCarloSettings ParseMonteCarlo(const YAML::Node& node, const std::string& file) {
  MonteCarloSettings mc;
  sweep_internal::ParseDraws(node, file, &mc);
  if (node["plant"])
    mc.plant = ParsePlantSpread(node["plant"], file, "monte_carlo.plant");
  return mc;
}

std::vector<SweepAxis> ParseGrid(const YAML::Node& node, const std::string& file,
                                 const std::string& base_yaml) {
  const YAML::Node full = YAML::Load(base_yaml);
  std::string sections;
  for (const auto& top : full)
    sections += (sections.empty() ? "" : ", ") + top.first.as<std::string>();
  return sweep_internal::ParseGrid(
      node, file, full, sweep_internal::MissingKeys::kRefuse,
      "no such key in the study configuration (paths are map keys and list indices "
      "joined by '.', under " +
          sections + ")");
}

// --- Rows -----------------------------------------------------------------------------

// The metric columns of results.csv, as metrics.json names them.
const std::vector<std::string>& MetricColumns() {
  static const std::vector<std::string> columns = {"iae_x",
                                                   "ise_x",
                                                   "mae_x",
                                                   "iae_theta",
                                                   "ise_theta",
                                                   "mae_theta",
                                                   "isci",
                                                   "fell",
                                                   "fell_at",
                                                   "peak_theta",
                                                   "peak_theta_after_start",
                                                   "peak_u",
                                                   "saturation_fraction",
                                                   "payload_recovery_s",
                                                   "payload_peak_x",
                                                   "payload_iae_x",
                                                   "samples",
                                                   "qp_fallbacks",
                                                   "rho_clamped_samples"};
  return columns;
}

// The columns of a sweep that charges computation, after MetricColumns.
const std::vector<std::string>& ComputeColumns() {
  static const std::vector<std::string> columns = {"deadline_misses", "compute_median_us",
                                                   "compute_p99_us", "compute_max_us"};
  return columns;
}

// Whether the sweep's runs may charge computation (its base, or an axis on it): then
// results.csv has ComputeColumns.
bool ChargesCompute(const SweepSpec& spec) {
  if (spec.base.integration.compute.mode != ComputeMode::kNone) return true;
  for (const SweepAxis& a : spec.grid) {
    if (a.key.rfind("simulation.compute", 0) == 0) return true;
  }
  return false;
}

// The metrics summarized in summary.json (over the runs that completed).
const std::vector<std::string>& SummaryMetrics() {
  static const std::vector<std::string> m = {
      "iae_x", "ise_x",      "mae_x",  "iae_theta",     "ise_theta",     "mae_theta",
      "isci",  "peak_theta", "peak_u", "payload_iae_x", "payload_peak_x"};
  return m;
}

std::vector<std::string> MetricFields(const RunMetrics& m) {
  const auto opt = [](const std::optional<double>& v) {
    return v ? NumberText(*v) : std::string();
  };
  return {NumberText(m.iae_x),
          NumberText(m.ise_x),
          NumberText(m.mae_x),
          NumberText(m.iae_theta),
          NumberText(m.ise_theta),
          NumberText(m.mae_theta),
          NumberText(m.isci),
          m.fell ? "true" : "false",
          opt(m.fell_at),
          NumberText(m.peak_theta),
          NumberText(m.peak_theta_after_start),
          NumberText(m.peak_u),
          NumberText(m.saturation_fraction),
          opt(m.payload_recovery_s),
          NumberText(m.payload_peak_x),
          NumberText(m.payload_iae_x),
          std::to_string(m.samples),
          std::to_string(m.fallbacks),
          std::to_string(m.rho_clamped_samples)};
}

// The run index of a row (job · controllers + controller), or nullopt for a row that
// does not belong to `spec`.
std::optional<std::size_t> RunOf(const SweepSpec& spec,
                                 const std::vector<std::string>& f) {
  const std::size_t columns = SweepColumns(spec).size();
  if (f.size() != columns) return std::nullopt;
  const std::optional<std::size_t> job = IndexOf(f[0]);
  const auto& names = spec.base.controllers;
  const auto it = std::find(names.begin(), names.end(), f[spec.grid.size() + 2]);
  if (!job || *job >= spec.jobs() || it == names.end()) return std::nullopt;
  return *job * names.size() + static_cast<std::size_t>(it - names.begin());
}

// --- Summary --------------------------------------------------------------------------

struct Tally {
  std::size_t runs = 0, falls = 0, failed = 0;
  std::map<std::string, std::vector<double>> metrics;
};

Json TallyJson(const Tally& t) {
  Json j;
  j["runs"] = t.runs;
  j["falls"] = t.falls;
  j["failed"] = t.failed;
  j["fall_rate"] =
      t.runs > 0
          ? Json(static_cast<double>(t.falls + t.failed) / static_cast<double>(t.runs))
          : Json(nullptr);
  j["metrics"] = sweep_internal::MetricStatsJson(t.metrics, SummaryMetrics());
  return j;
}

// --- The result folder ----------------------------------------------------------------

std::filesystem::path PartialOf(const std::filesystem::path& out) {
  return out.string() + ".partial";
}

std::string ReadText(const std::filesystem::path& path) { return ReadInputFile(path); }

// Runs python3 scripts/plot_sweep.py; the figures it wrote.
void RenderSweepFigures(const std::filesystem::path& dir, const SweepSpec& spec) {
  std::vector<std::string> args = {dir.string()};
  for (const std::string& name : spec.base.controllers)
    args.push_back(name + "=" + ControllerLabel(name));
  RunFigureScript("plot_sweep.py", args);
}

}  // namespace

std::vector<std::string> MonteCarloParameters() { return PlantSpreadParameters(); }

std::size_t SweepSpec::cells() const { return SweepCells(grid); }

std::size_t SweepSpec::draws() const {
  return monte_carlo.draws > 0 ? static_cast<std::size_t>(monte_carlo.draws) : 1;
}

SweepSpec ParseSweepSpec(const std::string& yaml_text, const std::string& origin,
                         const std::filesystem::path& folder) {
  const YAML::Node root = yaml::LoadText(yaml_text, origin);
  if (!root.IsMap())
    throw InputError(origin, "",
                     "expected a mapping (base, controllers, grid, monte_carlo)");
  yaml::RejectUnknownKeys(root, {"base", "controllers", "grid", "monte_carlo"}, origin,
                          "");
  if (!root["grid"] && !root["monte_carlo"]) {
    throw InputError(origin, "", "a sweep needs a grid, a monte_carlo section, or both");
  }
  SweepSpec spec;
  spec.source = origin;
  if (root["base"]) spec.base = LoadBase(root["base"], origin, folder);
  if (root["controllers"]) {
    YAML::Node c;
    c["controllers"] = root["controllers"];
    try {
      spec.base.controllers = ParseStudyConfig(YAML::Dump(c), origin).controllers;
    } catch (const InputError& e) {
      throw InputError(origin, e.field(), e.problem());
    }
  }
  const std::string base_yaml = StudyConfigYaml(spec.base);
  if (root["grid"]) spec.grid = ParseGrid(root["grid"], origin, base_yaml);
  if (root["monte_carlo"])
    spec.monte_carlo = ParseMonteCarlo(root["monte_carlo"], origin);
  CheckSweepRuns(spec.cells(), spec.draws(), spec.base.controllers.size(), origin);
  for (std::size_t cell = 0; cell < spec.cells(); ++cell) {  // every cell, before any run
    ThrowIfInterrupted();
    const auto values = CellValues(spec.grid, cell);
    try {
      ParseStudyConfig(ConfigWith(base_yaml, values), origin);
    } catch (const InputError& e) {
      std::string at;
      for (const auto& [k, v] : values) at += (at.empty() ? "" : ", ") + k + " = " + v;
      throw InputError(origin, "grid",
                       "the cell " + at + " is not a valid configuration: " + e.field() +
                           ": " + e.problem());
    }
  }
  return spec;
}

SweepSpec LoadSweepSpec(const std::filesystem::path& path) {
  return ParseSweepSpec(ReadText(path), path.string(), path.parent_path());
}

std::string SweepSpecYaml(const SweepSpec& spec) {
  std::string out = "base:\n";
  std::istringstream base(StudyConfigYaml(spec.base));
  for (std::string line; std::getline(base, line);) out += "  " + line + "\n";
  if (!spec.grid.empty()) {
    out += "grid:\n";
    for (const SweepAxis& a : spec.grid) {
      out += "  " + a.key + ": [" + Join(a.values) + "]\n";
    }
  }
  const MonteCarloSettings& mc = spec.monte_carlo;
  if (mc.draws > 0) {
    out += "monte_carlo:\n";
    out += "  draws: " + std::to_string(mc.draws) + "\n";
    out += "  seed: " + std::to_string(mc.seed) + "\n";
    out += std::string("  noise_seeds: ") + (mc.noise_seeds ? "true" : "false") + "\n";
    out += "  plant: " + PlantSpreadYaml(mc.plant) + "\n";
  }
  return out;
}

SweepJob MakeSweepJob(const SweepSpec& spec, std::size_t index) {
  SweepJob job;
  job.index = index;
  job.cell = index / spec.draws();
  job.draw = index % spec.draws();
  const auto values = CellValues(spec.grid, job.cell);
  for (const auto& [key, value] : values) job.values.push_back(value);
  job.config =
      values.empty()
          ? spec.base
          : ParseStudyConfig(ConfigWith(StudyConfigYaml(spec.base), values), spec.source);
  job.config.source = spec.source;
  const MonteCarloSettings& mc = spec.monte_carlo;
  job.simulated = job.config.plant;
  if (mc.draws > 0) {
    job.simulated = DrawPlant(job.config.plant, mc.plant, mc.seed, job.draw);
    if (mc.noise_seeds) job.config.scenario.noise.seed += job.draw;
  }
  return job;
}

std::vector<std::string> SweepColumns(const SweepSpec& spec) {
  std::vector<std::string> c = {"job"};
  for (const SweepAxis& a : spec.grid) c.push_back(a.key);
  c.push_back("draw");
  c.push_back("controller");
  for (const std::string& m : MetricColumns()) c.push_back(m);
  if (ChargesCompute(spec)) {
    for (const std::string& m : ComputeColumns()) c.push_back(m);
  }
  c.push_back("noise_seed");
  c.push_back("error");
  return c;
}

std::string SweepRow(const SweepSpec& spec, std::size_t run) {
  const std::size_t nc = spec.base.controllers.size();
  const std::size_t index = run / nc;
  const std::string& name = spec.base.controllers[run % nc];
  std::vector<std::string> f = {std::to_string(index)};
  std::string error;
  const bool charges = ChargesCompute(spec);
  std::vector<std::string> metrics(MetricColumns().size() +
                                   (charges ? ComputeColumns().size() : 0));
  std::uint64_t noise_seed = 0;
  try {
    const SweepJob job = MakeSweepJob(spec, index);
    for (const std::string& v : job.values) f.push_back(v);
    noise_seed = job.config.scenario.noise.seed;
    try {
      const ClosedLoopResult r =
          RunController(job.config.Settings(name), job.config.scenario, job.config.plant,
                        job.simulated, job.config.integration);
      metrics = MetricFields(r.metrics);
      if (charges) {
        metrics.push_back(std::to_string(r.metrics.deadline_misses));
        metrics.push_back(NumberText(r.metrics.compute_median_us));
        metrics.push_back(NumberText(r.metrics.compute_p99_us));
        metrics.push_back(NumberText(r.metrics.compute_max_us));
      }
      if (r.metrics.diverged) error = "the simulation diverged: " + r.metrics.divergence;
    } catch (const std::exception& e) {
      error = e.what();
    }
  } catch (const std::exception& e) {  // cannot happen for a checked spec
    for (const auto& [key, value] : CellValues(spec.grid, index / spec.draws()))
      f.push_back(value);
    error = e.what();
  }
  f.push_back(std::to_string(index % spec.draws()));
  f.push_back(name);
  for (std::string& m : metrics) f.push_back(std::move(m));
  f.push_back(std::to_string(noise_seed));
  f.push_back(error);
  return CsvLine(f);
}

std::string SweepSummaryJson(const SweepSpec& spec,
                             const std::vector<std::string>& rows) {
  const std::vector<std::string> columns = SweepColumns(spec);
  const auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(columns.begin(), columns.end(), name) -
                                    columns.begin());
  };
  const std::size_t c_fell = column("fell"), c_error = column("error");
  const std::size_t c_controller = spec.grid.size() + 2;
  std::map<std::string, Tally> overall;
  std::map<std::pair<std::size_t, std::string>, Tally> cells;
  for (const std::string& line : rows) {
    const std::vector<std::string> f = SplitCsvLine(line);
    const std::optional<std::size_t> run = RunOf(spec, f);
    if (!run)
      throw std::runtime_error("a row of results.csv does not belong to this sweep");
    const std::size_t cell = *run / spec.base.controllers.size() / spec.draws();
    const std::string& name = f[c_controller];
    for (Tally* t : {&overall[name], &cells[{cell, name}]}) {
      ++t->runs;
      if (!f[c_error].empty()) {
        ++t->failed;
        continue;
      }
      if (f[c_fell] == "true") {
        ++t->falls;
        continue;
      }
      for (const std::string& m : SummaryMetrics()) {
        if (const std::optional<double> v = ParseFiniteNumber(f[column(m)]))
          t->metrics[m].push_back(*v);
      }
    }
  }
  Json root;
  root["source"] = "results.csv";
  root["jobs"] = spec.jobs();
  root["draws"] = spec.draws();
  root["controllers"] = spec.base.controllers;
  root["grid"] = sweep_internal::GridJson(spec.grid);
  root["definitions"] =
      "fall_rate: share of the runs in which the robot fell or the run failed (its error "
      "in results.csv); metrics: mean, standard deviation and 95 % confidence interval "
      "(Student t) over the runs that completed without falling";
  Json per = Json::object();
  for (const std::string& name : spec.base.controllers)
    per[name] = TallyJson(overall[name]);
  root["overall"] = per;
  Json cell_list = Json::array();
  for (std::size_t cell = 0; cell < spec.cells(); ++cell) {
    Json c;
    c["values"] = sweep_internal::CellValuesJson(spec.grid, cell);
    Json ctl = Json::object();
    for (const std::string& name : spec.base.controllers)
      ctl[name] = TallyJson(cells[{cell, name}]);
    c["controllers"] = ctl;
    cell_list.push_back(c);
  }
  root["cells"] = cell_list;
  return root.dump(1) + "\n";
}

SweepOutcome RunSweep(const SweepSpec& spec, JobRunner& runner,
                      const SweepOptions& options) {
  SweepTable table;
  table.columns = SweepColumns(spec);
  table.spec_yaml = SweepSpecYaml(spec);
  table.runs = spec.runs();
  table.row = [&spec](std::size_t run) { return SweepRow(spec, run); };
  table.run_of = [&spec](const std::vector<std::string>& f) { return RunOf(spec, f); };
  table.summary = [&spec](const std::vector<std::string>& rows) {
    return SweepSummaryJson(spec, rows);
  };
  table.figures = [&spec](const std::filesystem::path& dir) {
    RenderSweepFigures(dir, spec);
  };
  return RunSweepTable(table, runner, options);
}

SweepOutcome RunSweepTable(const SweepTable& table, JobRunner& runner,
                           const SweepOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::filesystem::path out = options.out, partial = PartialOf(out);
  const std::string header = CsvLine(table.columns);
  const std::string& spec_yaml = table.spec_yaml;
  std::vector<std::string> kept;  // rows of the interrupted sweep (root)
  std::string problem;            // InputError on the root, for every process
  // On the root, for the whole run: a second sweep (or --resume) on this folder stops.
  std::optional<FolderLock> lock;
  if (runner.root()) {
    try {
      const std::string o = out.string(), p = partial.string();
      CheckFileNameLength(partial);
      const std::filesystem::path parent_folder =
          out.has_parent_path() ? out.parent_path() : std::filesystem::path(".");
      if (std::filesystem::is_directory(parent_folder)) lock.emplace(out);
      if (std::filesystem::exists(out)) {
        throw InputError(o, "",
                         options.resume ? "holds a complete sweep: nothing to resume"
                                        : "exists: a sweep writes a new folder (choose "
                                          "another, or remove it)");
      }
      const std::filesystem::path parent =
          out.has_parent_path() ? out.parent_path() : std::filesystem::path(".");
      if (!std::filesystem::is_directory(parent)) {
        throw InputError(o, "",
                         "its parent folder " + parent.string() + " does not exist");
      }
      if (options.resume) {
        if (!std::filesystem::is_directory(partial)) {
          throw InputError(p, "", "no interrupted sweep to resume here");
        }
        if (ReadText(partial / "sweep.yaml") != spec_yaml) {
          throw InputError(
              (partial / "sweep.yaml").string(), "",
              "the interrupted sweep was another one (its sweep.yaml differs "
              "from this sweep)");
        }
        const std::string results = (partial / "results.csv").string();
        const std::string text = ReadText(partial / "results.csv");
        std::istringstream lines(text);
        CsvReader csv(lines, results);
        std::vector<std::string> fields;
        if (!csv.Next(&fields) || fields != table.columns) {
          throw InputError(results, "", "its header is not this sweep's");
        }
        std::set<std::size_t> seen;
        std::size_t complete = csv.offset();  // bytes of whole records
        while (csv.Next(&fields)) {
          if (!csv.ended()) break;  // cut by the interruption
          complete = csv.offset();
          const std::string line = CsvLine(fields);
          const std::optional<std::size_t> run = table.run_of(fields);
          if (!run) {
            throw InputError(
                results, csv.where(),
                "a row does not belong to this sweep: " + line.substr(0, 60));
          }
          if (seen.insert(*run).second) kept.push_back(line);
        }
        if (complete < text.size()) {  // drop the cut line before appending
          WriteFileAtomically(partial / "results.csv",
                              [&](std::ostream& s) { s << text.substr(0, complete); });
        }
      } else {
        if (std::filesystem::exists(partial)) {
          throw InputError(
              p, "",
              "an interrupted sweep is here: --resume continues it (or remove "
              "it)");
        }
        std::error_code ec;
        std::filesystem::create_directory(partial, ec);
        if (ec) throw InputError(p, "", "cannot be created (" + ec.message() + ")");
        WriteFileAtomically(partial / "sweep.yaml",
                            [&](std::ostream& s) { s << spec_yaml; });
        WriteFileAtomically(partial / "results.csv",
                            [&](std::ostream& s) { s << header << "\n"; });
      }
    } catch (const InputError& e) {
      problem = e.what();
    }
  }
  problem = runner.Broadcast(problem);
  if (!problem.empty()) throw InputError("", "", problem);

  // The runs still to do, the same list on every process.
  std::string todo;
  if (runner.root()) {
    std::set<std::size_t> done;
    for (const std::string& row : kept) done.insert(*table.run_of(SplitCsvLine(row)));
    for (std::size_t r = 0; r < table.runs; ++r) {
      if (!done.count(r)) todo += std::to_string(r) + "\n";
    }
  }
  todo = runner.Broadcast(todo);
  std::vector<std::size_t> pending;
  std::istringstream lines(todo);
  for (std::string line; std::getline(lines, line);) pending.push_back(std::stoul(line));

  std::ofstream log;
  std::size_t finished = kept.size();
  if (runner.root()) {
    log.open(partial / "results.csv", std::ios::app | std::ios::binary);
    if (!log)
      throw std::runtime_error("cannot append to " + (partial / "results.csv").string());
  }
  // A signal stops the runs under way (they are not rows); the finished ones stay.
  const auto interrupted = [&](const Interrupted& e) {
    return Interrupted(e.signal(), partial.string() + " keeps the " +
                                       std::to_string(finished) +
                                       " finished rows; add --resume to continue");
  };
  std::vector<std::string> rows;
  try {
    ThrowIfInterrupted();
    rows = runner.Run(
        pending, [&](std::size_t run) { return table.row(run); },
        [&](std::size_t, const std::string& row) {
          log << row << "\n" << std::flush;
          if (!log)
            throw std::runtime_error("cannot write " +
                                     (partial / "results.csv").string());
          ++finished;
          if (options.progress) options.progress(finished, table.runs);
        });
  } catch (const Interrupted& e) {
    throw interrupted(e);
  }

  SweepOutcome outcome;
  outcome.runs = table.runs;
  outcome.reused = kept.size();
  outcome.out = out;
  if (runner.root()) {
    log.close();
    std::vector<std::pair<std::size_t, std::string>> all;
    for (const std::string& row : kept)
      all.emplace_back(*table.run_of(SplitCsvLine(row)), row);
    for (std::size_t k = 0; k < pending.size(); ++k)
      all.emplace_back(pending[k], rows[k]);
    std::sort(all.begin(), all.end());
    std::vector<std::string> ordered;
    for (auto& [run, row] : all) ordered.push_back(std::move(row));
    WriteFileAtomically(partial / "results.csv", [&](std::ostream& s) {
      s << header << "\n";
      for (const std::string& row : ordered) s << row << "\n";
    });
    WriteFileAtomically(partial / "summary.json",
                        [&](std::ostream& s) { s << table.summary(ordered); });
    if (options.figures && table.figures) table.figures(partial);
    std::filesystem::rename(partial, out);
  }
  outcome.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return outcome;
}

}  // namespace ampc
