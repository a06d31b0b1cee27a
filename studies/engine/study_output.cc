#include "ampc/studies/engine/study_output.h"

#include <dlfcn.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include "ampc/common/csv.h"
#include "ampc/common/number_text.h"
#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/interrupt.h"
#include "ampc/studies/engine/output_file.h"
#include "ampc/studies/report/model_error.h"
#include "ampc/studies/report/report.h"

namespace ampc {

Trace ClosedLoopTrace(const ClosedLoopResult& run) {
  bool with_qp = false;
  bool with_rho_hat = false;
  for (const ClosedLoopRow& r : run.rows) {
    with_qp = with_qp || r.controller.has_qp;
    with_rho_hat = with_rho_hat || !std::isnan(r.controller.rho_hat);
  }
  Trace trace;
  trace.num_links = run.num_links;
  trace.extra_columns = {"x_ref", "theta_ref", "x_meas", "theta_meas"};
  if (with_qp) {
    for (const char* c :
         {"qp_status", "qp_iterations", "qp_time_us", "mpc_cost", "slack", "fallback"}) {
      trace.extra_columns.emplace_back(c);
    }
  }
  if (with_rho_hat) {
    trace.extra_columns.emplace_back("rho");
    trace.extra_columns.emplace_back("rho_hat");
  }
  const bool charged = run.metrics.compute_charged;
  if (charged) {
    trace.extra_columns.emplace_back("compute_us");
    trace.extra_columns.emplace_back("delay_us");
  }
  trace.rows.reserve(run.rows.size());
  for (const ClosedLoopRow& r : run.rows) {
    TraceRow row;
    row.t = r.t;
    row.q = r.q;
    row.qd = r.qd;
    row.theta_cog = r.theta_cog;
    row.payload = r.payload;
    row.u = r.u;
    row.extra = {r.x_ref, r.theta_ref, r.x_meas, r.theta_meas};
    if (with_qp) {
      row.extra.push_back(static_cast<double>(r.controller.qp_status));
      row.extra.push_back(r.controller.qp_iterations);
      row.extra.push_back(r.controller.qp_time_us);
      row.extra.push_back(r.controller.cost);
      row.extra.push_back(r.controller.slack);
      row.extra.push_back(r.controller.fallback ? 1.0 : 0.0);
    }
    if (with_rho_hat) {
      row.extra.push_back(r.rho);
      row.extra.push_back(r.controller.rho_hat);
    }
    if (charged) {
      row.extra.push_back(r.compute_s * 1e6);
      row.extra.push_back(r.delay_s * 1e6);
    }
    trace.rows.push_back(std::move(row));
  }
  return trace;
}

std::vector<std::string> StudyOutputNames() {
  return {"metrics.json",
          "timing.json",
          "config.yaml",
          "statistics.json",
          "per_seed.csv",
          "report.md",
          "traces",
          "figures",
          "departures.json",
          "claims.json",
          "metrics_noise_free.json",
          "model_error.csv",
          "plant_draws.csv"};
}

namespace {

// A python3 with matplotlib: $AMPC_PYTHON, then Debian's /usr/bin/python3.
std::string PythonCommand() {
  if (const char* env = std::getenv("AMPC_PYTHON"); env != nullptr && *env != '\0')
    return env;
  return "/usr/bin/python3";
}

// `s` as one word of a shell command line (appended to `cmd`, after a space).
void AppendShellWord(const std::string& s, std::string* cmd) {
  cmd->append(" '");
  for (char c : s) {
    if (c == '\'') {
      cmd->append("'\\''");
    } else {
      cmd->push_back(c);
    }
  }
  cmd->push_back('\'');
}

// Runs scripts/plot_study.py on `dir` with each controller's label; returns the figure
// files it wrote, relative to `dir`.
std::vector<std::string> RenderFigures(const std::filesystem::path& dir,
                                       const std::vector<StudyRun>& runs) {
  std::vector<std::string> args = {dir.string()};
  for (const StudyRun& r : runs) args.push_back(r.name + "=" + ControllerLabel(r.name));
  std::vector<std::string> figures;
  for (const std::string& line : RunFigureScript("plot_study.py", args)) {
    figures.push_back(std::filesystem::relative(line, dir).string());
  }
  return figures;
}

void WriteText(const std::filesystem::path& path, const std::string& text) {
  WriteFileAtomically(path, [&](std::ostream& out) { out << text; });
}

}  // namespace

std::filesystem::path FigureScriptPath(const std::string& script) {
  namespace fs = std::filesystem;
  // The scripts sit in PREFIX/share/ampc/scripts (the build tree mirrors it); reached
  // from the shared library holding this code (PREFIX/lib: also when Python loads it)
  // and from the running executable (PREFIX/bin: also a static build).
  std::vector<fs::path> dirs;
  Dl_info info{};
  if (dladdr(reinterpret_cast<const void*>(&FigureScriptPath), &info) != 0 &&
      info.dli_fname != nullptr && *info.dli_fname != '\0') {
    std::error_code ec;
    const fs::path lib = fs::canonical(info.dli_fname, ec);
    if (!ec) dirs.push_back(lib.parent_path() / AMPC_SCRIPTS_FROM_LIBDIR);
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) dirs.push_back(exe.parent_path() / AMPC_SCRIPTS_FROM_BINDIR);
  std::string looked;
  for (const fs::path& d : dirs) {
    const fs::path p = (d / script).lexically_normal();
    if (fs::is_regular_file(p, ec)) return p;
    looked += (looked.empty() ? "" : ", ") + p.string();
  }
  throw std::runtime_error("figure script " + script + " not found (looked for " +
                           (looked.empty() ? std::string("nothing") : looked) +
                           "); reinstall ampc or run with --no-figures");
}

std::vector<std::string> RunFigureScript(const std::string& script,
                                         const std::vector<std::string>& args) {
  const std::filesystem::path path = FigureScriptPath(script);
  std::string cmd = PythonCommand();
  AppendShellWord(path.string(), &cmd);
  for (const std::string& a : args) AppendShellWord(a, &cmd);
  cmd.append(" 2>&1");
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) throw std::runtime_error("cannot run " + cmd);
  std::string out;
  char buf[4096];
  while (std::size_t n = fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
  const int status = pclose(pipe);
  ThrowIfInterrupted();  // the signal reached the script too: not a script failure
  if (status != 0) {
    throw std::runtime_error("figure script failed (" + path.string() + "): " + out);
  }
  std::vector<std::string> lines;
  std::istringstream text(out);
  for (std::string line; std::getline(text, line);) {
    if (!line.empty()) lines.push_back(line);
  }
  return lines;
}

std::string PlantDrawsCsv(const StudyConfig& config,
                          const std::vector<std::uint64_t>& seeds) {
  std::vector<std::string> header = {"seed"};
  for (const auto& [name, value] : SpreadValues(config.plant, config.uncertainty.plant))
    header.push_back(name);
  std::string csv = CsvLine(header) + "\n";
  for (const std::uint64_t seed : seeds) {
    std::vector<std::string> row = {std::to_string(seed)};
    for (const auto& [name, value] :
         SpreadValues(SeedPlant(config, seed), config.uncertainty.plant)) {
      row.push_back(NumberText(value));
    }
    csv += CsvLine(row) + "\n";
  }
  return csv;
}

void WriteStudyOutputs(const StudyConfig& config, const std::vector<StudyRun>& runs,
                       const StudyOutputOptions& options) {
  OutputFolder folder(options.out_dir, StudyOutputNames());
  const std::filesystem::path& dir = folder.staging();
  for (const StudyRun& r : runs) {
    const Trace trace = ClosedLoopTrace(r.result);
    WriteFileAtomically(dir / "traces" / (r.name + ".csv"),
                        [&](std::ostream& out) { WriteTraceCsv(out, trace); });
  }
  WriteText(dir / "metrics.json", MetricsJson(config.scenario, runs));
  WriteText(dir / "timing.json", TimingJson(runs));
  std::string settings_line;
  if (options.departures) {
    settings_line = options.departures->settings == "paper"
                        ? "# settings: paper (the paper's values applied over the "
                          "configuration: ampc study paper --settings paper)\n"
                        : "# settings: ours (the configuration as given; report.md and "
                          "departures.json list where it departs from the paper)\n";
    WriteText(dir / "departures.json", DeparturesJson(*options.departures));
  }
  WriteText(dir / "config.yaml", settings_line + StudyConfigYaml(config));
  // Before the figures: the figure script plots model_error.csv.
  const ModelErrorTable model_error = ComputeModelError(config);
  WriteText(dir / "model_error.csv", ModelErrorCsv(model_error));
  std::vector<std::string> figures;
  if (options.figures) figures = RenderFigures(dir, runs);
  const bool with_seeds = !options.seed_runs.empty();
  if (with_seeds) {
    WriteText(dir / "statistics.json",
              StatisticsJson(options.seeds, options.seed_runs, &config.uncertainty));
    WriteText(dir / "per_seed.csv", PerSeedCsv(options.seeds, options.seed_runs));
    if (!config.uncertainty.plant.empty()) {
      WriteText(dir / "plant_draws.csv", PlantDrawsCsv(config, options.seeds));
    }
  }
  const ClaimMargins& margins = config.claims.margins;
  const std::vector<ControllerSamples> judged =
      with_seeds ? options.seed_runs : SamplesOf(runs);
  const bool with_noise_free = !options.noise_free.empty();
  WriteText(dir / "claims.json",
            ClaimsJson(margins,
                       CheckPaperClaims(judged, margins,
                                        with_noise_free ? &options.noise_free : nullptr),
                       CheckBeyondPaperClaims(judged, margins)));
  if (with_noise_free) {
    Scenario quiet = config.scenario;
    quiet.noise.sigma_x = 0.0;
    quiet.noise.sigma_theta = 0.0;
    WriteText(dir / "metrics_noise_free.json", MetricsJson(quiet, options.noise_free));
  }
  std::string report = ReportMarkdown(config.scenario, config.source, runs, figures,
                                      with_seeds ? &options.seed_runs : nullptr, margins,
                                      with_noise_free ? &options.noise_free : nullptr,
                                      &config.uncertainty, config.integration.compute);
  // The model-error section goes before the figures (at the end without them).
  const std::size_t figures_at = report.find("\n## Figures\n");
  report.insert(figures_at == std::string::npos ? report.size() : figures_at,
                ModelErrorMarkdown(model_error));
  if (options.departures) {
    report = InsertAfterTitle(report, DeparturesMarkdown(*options.departures));
  }
  WriteText(dir / "report.md", report);
  ThrowIfInterrupted();  // an interrupted run replaces nothing
  folder.Publish();
}

}  // namespace ampc
