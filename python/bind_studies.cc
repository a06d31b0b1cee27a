// studies/ and identification/: the controller table and its parameter spaces, the
// scenario and study configuration, the study engine (one run, a study, in memory),
// autotuning, sweeps, and LPV identification from arrays.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "ampc/identification/log_data.h"
#include "ampc/identification/lpv_identification.h"
#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/engine/study_engine.h"
#include "ampc/studies/engine/study_output.h"
#include "ampc/studies/report/report.h"
#include "ampc/studies/sweeps/job_runner.h"
#include "ampc/studies/sweeps/sweep.h"
#include "ampc/studies/tuning/autotune.h"
#include "bindings_internal.h"

namespace ampc::python {
namespace {

const char* KindName(SettingKind k) {
  switch (k) {
    case SettingKind::kNumber:
      return "number";
    case SettingKind::kInteger:
      return "integer";
    case SettingKind::kFlag:
      return "flag";
    case SettingKind::kText:
      return "text";
    case SettingKind::kNumbers:
      return "numbers";
  }
  return "?";
}

py::dict ParameterDict(const Parameter& p) {
  py::dict d;
  d["name"] = p.name;
  d["default"] = p.default_value;
  d["lower"] = p.lower;
  d["upper"] = p.upper;
  d["log_scale"] = p.log_scale;
  d["integer"] = p.integer;
  return d;
}

py::list SpaceList(const ParameterSpace& space) {
  py::list out;
  for (const Parameter& p : space.parameters()) out.append(ParameterDict(p));
  return out;
}

py::object SpecDefault(const SettingSpec& s) {
  switch (s.kind) {
    case SettingKind::kNumber:
      return py::float_(s.number);
    case SettingKind::kInteger:
      return py::int_(static_cast<long>(s.number));
    case SettingKind::kFlag:
      return py::bool_(s.flag);
    case SettingKind::kText:
      return py::str(s.text);
    case SettingKind::kNumbers:
      return py::cast(s.numbers);
  }
  return py::none();
}

py::dict ControllerInfo(const std::string& name) {
  const auto def = GetController(name, "name");
  py::dict d;
  d["name"] = def->name;
  d["label"] = def->label;
  d["description"] = def->description;
  py::list settings;
  for (const SettingSpec& s : def->settings) {
    py::dict e;
    e["key"] = s.key;
    e["kind"] = KindName(s.kind);
    e["doc"] = s.doc;
    e["default"] = SpecDefault(s);
    e["min"] = s.min;
    e["max"] = s.max;
    e["choices"] = s.choices;
    e["tuned"] = s.search.has_value();
    settings.append(e);
  }
  d["settings"] = settings;
  d["parameter_space"] = SpaceList(def->parameter_space());
  return d;
}

py::object GetSetting(const ControllerSettings& c, const std::string& key) {
  switch (c.Spec(key).kind) {
    case SettingKind::kNumber:
      return py::float_(c.Number(key));
    case SettingKind::kInteger:
      return py::int_(c.Integer(key));
    case SettingKind::kFlag:
      return py::bool_(c.Flag(key));
    case SettingKind::kText:
      return py::str(c.Text(key));
    case SettingKind::kNumbers:
      return py::cast(c.Numbers(key));
  }
  return py::none();
}

void SetSetting(ControllerSettings& c, const std::string& key, const py::object& v) {
  switch (c.Spec(key).kind) {
    case SettingKind::kNumber:
    case SettingKind::kInteger:
      c.SetNumber(key, v.cast<double>());
      return;
    case SettingKind::kFlag:
      c.SetFlag(key, v.cast<bool>());
      return;
    case SettingKind::kText:
      c.SetText(key, v.cast<std::string>());
      return;
    case SettingKind::kNumbers:
      if (py::isinstance<py::float_>(v) || py::isinstance<py::int_>(v)) {
        c.SetNumbers(key, std::vector<double>(c.Numbers(key).size(), v.cast<double>()));
      } else {
        c.SetNumbers(key, v.cast<std::vector<double>>());
      }
      return;
  }
}

// The trace CSV's columns (ClosedLoopTrace) as numpy arrays.
py::dict TraceDict(const ClosedLoopResult& run) {
  const Trace trace = ClosedLoopTrace(run);
  const std::vector<std::string> columns = trace.Columns();
  const std::size_t n = trace.rows.size();
  const int links = trace.num_links;
  std::vector<py::array_t<double>> arrays;
  std::vector<double*> data;
  for (std::size_t c = 0; c < columns.size(); ++c) {
    arrays.emplace_back(static_cast<py::ssize_t>(n));
    data.push_back(arrays.back().mutable_data());
  }
  for (std::size_t k = 0; k < n; ++k) {
    const TraceRow& r = trace.rows[k];
    std::size_t c = 0;
    data[c++][k] = r.t;
    data[c++][k] = r.q(0);
    for (int i = 0; i < links; ++i) data[c++][k] = r.q(1 + i);
    data[c++][k] = r.qd(0);
    for (int i = 0; i < links; ++i) data[c++][k] = r.qd(1 + i);
    data[c++][k] = r.theta_cog;
    data[c++][k] = r.payload;
    data[c++][k] = r.u;
    for (double e : r.extra) data[c++][k] = e;
  }
  py::dict d;
  for (std::size_t c = 0; c < columns.size(); ++c) d[py::str(columns[c])] = arrays[c];
  return d;
}

py::object JsonLoads(const std::string& text) {
  return py::module_::import("json").attr("loads")(text);
}

// metrics.json as `ampc study paper` writes it, as Python objects.
py::object MetricsOf(const Scenario& scenario, const std::vector<StudyRun>& runs) {
  return JsonLoads(MetricsJson(scenario, runs));
}

py::dict RunResult(const ClosedLoopResult& result, const Scenario& scenario,
                   const std::string& name, bool trace) {
  py::dict d;
  const py::object all = MetricsOf(scenario, {StudyRun{name, result}});
  d["metrics"] = all["controllers"][py::str(name)];
  d["wall_time_s"] = result.wall_time_s;
  if (trace) d["trace"] = TraceDict(result);
  return d;
}

class PyCascade {
 public:
  explicit PyCascade(std::unique_ptr<CascadeController> c) : c_(std::move(c)) {}
  py::dict Step(double t, double x_ref, double x, double theta, double rho) {
    const CascadeOutput o = c_->Step(Measurement(t, x_ref, x, theta, rho));
    py::dict d;
    d["torque"] = o.torque;
    d["theta_ref"] = o.theta_ref;
    if (o.has_qp) {
      d["qp_status"] = std::string(to_string(o.qp_status));
      d["qp_iterations"] = o.qp_iterations;
      d["qp_time_us"] = o.qp_time_us;
      d["cost"] = o.cost;
      d["slack"] = o.slack;
      d["fallback"] = o.fallback;
    }
    return d;
  }
  double Torque(double t, double x_ref, double x, double theta, double rho) {
    return c_->Step(Measurement(t, x_ref, x, theta, rho)).torque;
  }
  void Reset() { c_->Reset(); }
  std::string Name() const { return std::string(c_->name()); }

 private:
  // A non-finite measurement would enter the controller's state (integrators, the
  // estimate) for good: ValueError naming it, the controller left as it was.
  static CascadeMeasurement Measurement(double t, double x_ref, double x, double theta,
                                        double rho) {
    return {ArgFinite(t, "t"), ArgFinite(x_ref, "x_ref"), ArgFinite(x, "x"),
            ArgFinite(theta, "theta"), ArgFinite(rho, "rho")};
  }

  std::unique_ptr<CascadeController> c_;
};

LogData LogFromArrays(const Eigen::VectorXd& t, const Eigen::MatrixXd& u,
                      const Eigen::MatrixXd& y, const Eigen::VectorXd& rho,
                      std::vector<std::string> input_names,
                      std::vector<std::string> output_names, const std::string& name) {
  const Eigen::Index n = t.size();
  const auto check = [&](const char* what, Eigen::Index rows) {
    if (rows != n) {
      throw py::value_error(std::string(what) + ": " + std::to_string(rows) +
                            " samples, t has " + std::to_string(n));
    }
  };
  check("u", u.rows());
  check("y", y.rows());
  check("rho", rho.size());
  if (n < 3) throw py::value_error("t: at least 3 samples are needed");
  for (Eigen::Index k = 1; k < n; ++k) {
    if (!(t(k) > t(k - 1))) {
      throw py::value_error("t: not strictly increasing at sample " + std::to_string(k));
    }
  }
  if (input_names.empty()) {
    for (Eigen::Index i = 0; i < u.cols(); ++i)
      input_names.push_back("u" + std::to_string(i));
  }
  if (output_names.empty()) {
    for (Eigen::Index i = 0; i < y.cols(); ++i)
      output_names.push_back("y" + std::to_string(i));
  }
  if (static_cast<Eigen::Index>(input_names.size()) != u.cols() ||
      static_cast<Eigen::Index>(output_names.size()) != y.cols()) {
    throw py::value_error("input_names/output_names: one name per column of u/y");
  }
  LogData log;
  log.file = name;
  log.ts = (t(n - 1) - t(0)) / static_cast<double>(n - 1);
  log.t = t;
  log.u = u;
  log.y = y;
  log.rho = rho;
  log.input_names = std::move(input_names);
  log.output_names = std::move(output_names);
  log.schedule_name = "rho";
  return log;
}

py::dict IdentifyFromArrays(const py::object& t_in, const py::object& u_in,
                            const py::object& y_in, const py::object& rho_in, int order,
                            const std::vector<double>& rho_grid, int min_segment_samples,
                            const std::vector<std::string>& inputs,
                            const std::vector<std::string>& outputs) {
  const Eigen::VectorXd t = ArgVector(t_in, "t");
  const Eigen::MatrixXd u = ArgMatrix(u_in, "u", t.size());
  const Eigen::MatrixXd y = ArgMatrix(y_in, "y", t.size());
  const Eigen::VectorXd rho = ArgVector(rho_in, "rho", t.size());
  for (const double r : rho_grid) ArgFinite(r, "rho_grid");
  const LogData log = LogFromArrays(t, u, y, rho, inputs, outputs, "<arrays>");
  LpvIdentificationSettings s;
  s.fit.order = order;
  s.rho_grid = rho_grid;
  s.min_segment_samples = min_segment_samples;
  LpvIdentificationResult result;
  LpvFile file;
  {
    py::gil_scoped_release release;
    result = IdentifyLpvModel(log, s);
    file = IdentifiedLpvFile(result, log);
  }
  py::dict d;
  d["model"] = result.model;
  d["file"] = file;
  py::list points;
  for (const IdentifiedPoint& p : result.points) {
    py::dict e;
    e["rho"] = p.rho;
    e["segments"] = p.segments;
    e["identified"] = p.fit.has_value();
    if (p.fit) {
      py::dict fit;
      for (std::size_t o = 0; o < p.fit->outputs.size(); ++o) {
        py::dict f;
        f["fit_percent"] = p.fit->outputs[o].fit_percent;
        f["residual_rms"] = p.fit->outputs[o].residual_rms;
        f["a"] = p.fit->outputs[o].a;
        f["b"] = p.fit->outputs[o].b;
        fit[py::str(log.output_names[o])] = f;
      }
      e["fit"] = fit;
      e["samples"] = p.fit->samples;
    }
    points.append(e);
  }
  d["points"] = points;
  return d;
}

}  // namespace

void BindStudies(py::module_& m) {
  // --- The controller table ---
  m.def("controllers", &RegisteredControllers, "Every registered controller's name.");
  m.def("controller_info", &ControllerInfo, py::arg("name"),
        "A controller's row: label, description, the fields of its configuration "
        "section (key, kind, doc, default, bounds, choices) and its parameter space.");
  m.def(
      "parameter_space",
      [](const std::string& name) {
        return SpaceList(GetController(name, "name")->parameter_space());
      },
      py::arg("name"),
      "The tunable numbers: name, default, lower, upper, log_scale, integer.");

  py::class_<PyCascade>(
      m, "CascadeController",
      "A built cascade: step(t, x_ref, x, theta, rho) → torque and more.")
      .def("step", &PyCascade::Step, py::arg("t"), py::arg("x_ref"), py::arg("x"),
           py::arg("theta"), py::arg("rho"))
      .def("torque", &PyCascade::Torque, py::arg("t"), py::arg("x_ref"), py::arg("x"),
           py::arg("theta"), py::arg("rho"), "step() returning the torque alone (fast).")
      .def("reset", &PyCascade::Reset)
      .def_property_readonly("name", &PyCascade::Name);

  py::class_<ControllerSettings>(
      m, "ControllerSettings",
      "One controller section: the defaults with fields replaced.")
      .def(py::init([](const std::string& name) { return DefaultSettings(name); }),
           py::arg("name"))
      .def_property_readonly("name", &ControllerSettings::name)
      .def("__getitem__", &GetSetting)
      .def("__setitem__", &SetSetting)
      .def("keys",
           [](const ControllerSettings& c) {
             std::vector<std::string> keys;
             for (const SettingSpec& s : c.definition().settings) keys.push_back(s.key);
             return keys;
           })
      .def("parameters", &ControllerSettings::Parameters,
           py::arg("names") = std::vector<std::string>())
      .def("set_parameters", &ControllerSettings::SetParameters, py::arg("names"),
           py::arg("values"))
      .def("parameter_space",
           [](const ControllerSettings& c) {
             return SpaceList(c.definition().parameter_space());
           })
      .def("validate", &ControllerSettings::Validate)
      .def("to_yaml", &ControllerSettingsYaml, py::arg("indent") = 0)
      .def(
          "build",
          [](const ControllerSettings& c, const PlantParameters& plant, double ts,
             double torque_limit) {
            return PyCascade(c.Build({plant, ts, torque_limit}));
          },
          py::arg("plant") = PlantParameters(), py::arg("ts") = 0.01,
          py::arg("torque_limit") = 15.0, ReleaseGil(),
          "Designs the controller on `plant` (its payload the nominal one).");

  // --- Scenario and configuration ---
  py::class_<PlantIntegration>(m, "PlantIntegration")
      .def(py::init<>())
      .def_property(
          "integrator", [](const PlantIntegration& p) { return ToString(p.integrator); },
          [](PlantIntegration& p, const std::string& v) {
            p.integrator = ParseIntegratorKind(v);
          })
      .def_readwrite("dt", &PlantIntegration::dt)
      .def_readwrite("rtol", &PlantIntegration::rtol)
      .def_property(
          "compute", [](const PlantIntegration& p) { return ToString(p.compute.mode); },
          [](PlantIntegration& p, const std::string& v) {
            p.compute.mode = ParseComputeMode(v);
          },
          "Computation charged as delay: none, measured or model.")
      .def_property(
          "compute_time", [](const PlantIntegration& p) { return p.compute.times; },
          [](PlantIntegration& p, const std::map<std::string, double>& v) {
            p.compute.times = v;
          },
          "Model time per step, s, by controller name ('default' for the rest).");

  py::class_<Scenario>(m, "Scenario", "Duration, Ts, plant, initial posture, schedules.")
      .def(py::init<>())
      .def_static("paper", &PaperScenario)
      .def_readwrite("duration", &Scenario::duration)
      .def_readwrite("ts", &Scenario::ts)
      .def_readwrite("plant", &Scenario::plant)
      .def_readwrite("initial_deg", &Scenario::initial_deg)
      .def_property(
          "reference", [](const Scenario& s) { return s.reference.points; },
          [](Scenario& s, std::vector<std::pair<double, double>> p) {
            s.reference.points = std::move(p);
          })
      .def_property(
          "payload", [](const Scenario& s) { return s.payload.points; },
          [](Scenario& s, std::vector<std::pair<double, double>> p) {
            s.payload.points = std::move(p);
          })
      .def_property(
          "noise_seed", [](const Scenario& s) { return s.noise.seed; },
          [](Scenario& s, std::uint64_t v) { s.noise.seed = v; })
      .def_property(
          "sigma_x", [](const Scenario& s) { return s.noise.sigma_x; },
          [](Scenario& s, double v) { s.noise.sigma_x = v; })
      .def_property(
          "sigma_theta", [](const Scenario& s) { return s.noise.sigma_theta; },
          [](Scenario& s, double v) { s.noise.sigma_theta = v; })
      .def_readwrite("torque_limit", &Scenario::torque_limit)
      .def_property_readonly("samples", &Scenario::samples)
      .def("validate", &Scenario::Validate);

  py::class_<StudyConfig>(m, "StudyConfig",
                          "Scenario, plant, controllers and their sections (YAML).")
      .def(py::init<>(), "The paper study's defaults.")
      .def_static("load", &LoadStudyConfig, py::arg("path"))
      .def_static("parse", &ParseStudyConfig, py::arg("yaml_text"),
                  py::arg("origin") = "<string>")
      .def("to_yaml", &StudyConfigYaml)
      .def_readwrite("scenario", &StudyConfig::scenario)
      .def_readwrite("plant", &StudyConfig::plant)
      .def_readwrite("controllers", &StudyConfig::controllers)
      .def_readwrite("integration", &StudyConfig::integration)
      .def("settings", &StudyConfig::Settings, py::arg("name"))
      .def(
          "set_settings",
          [](StudyConfig& c, const ControllerSettings& s) {
            c.sections.insert_or_assign(s.name(), s);
          },
          py::arg("settings"), "Replaces the section of settings.name.");

  // --- The engine ---
  m.def(
      "run_controller",
      [](const py::object& controller, const Scenario& scenario,
         const PlantParameters& plant, const PlantIntegration& integration, bool trace) {
        const ControllerSettings settings =
            py::isinstance<py::str>(controller)
                ? DefaultSettings(controller.cast<std::string>())
                : controller.cast<ControllerSettings>();
        ClosedLoopResult result;
        {
          py::gil_scoped_release release;
          result = RunController(settings, scenario, plant, integration);
        }
        return RunResult(result, scenario, settings.name(), trace);
      },
      py::arg("controller"), py::arg("scenario") = PaperScenario(),
      py::arg("plant") = PlantParameters(), py::arg("integration") = PlantIntegration(),
      py::arg("trace") = true,
      "One controller (a name or ControllerSettings) on one scenario, in memory: "
      "{'metrics': {...as metrics.json}, 'trace': {column: array}, 'wall_time_s'}.");
  m.def(
      "run_study",
      [](const StudyConfig& config, long long threads_in, bool traces) {
        const int threads = ArgThreads(threads_in);
        std::vector<StudyRun> runs;
        {
          py::gil_scoped_release release;
          runs = RunStudy(config, {}, threads);
        }
        py::dict d;
        d["metrics"] = MetricsOf(config.scenario, runs);
        d["timing"] = JsonLoads(TimingJson(runs));
        if (traces) {
          py::dict t;
          for (const StudyRun& r : runs) t[py::str(r.name)] = TraceDict(r.result);
          d["traces"] = t;
        }
        return d;
      },
      py::arg("config") = StudyConfig(), py::arg("threads") = 1, py::arg("traces") = true,
      "Every configured controller on the scenario, in memory: {'metrics': metrics.json "
      "as ampc study paper writes it, 'timing': ..., 'traces': {name: {column: "
      "array}}}.");
  m.def(
      "write_study",
      [](const StudyConfig& config, const std::filesystem::path& out,
         long long threads_in, bool figures) {
        const int threads = ArgThreads(threads_in);
        py::gil_scoped_release release;
        const std::vector<StudyRun> runs = RunStudy(config, {}, threads);
        StudyOutputOptions o;
        o.out_dir = out;
        o.figures = figures;
        WriteStudyOutputs(config, runs, o);
      },
      py::arg("config"), py::arg("out"), py::arg("threads") = 1,
      py::arg("figures") = false,
      "The study written as `ampc study paper --out` writes it.");

  // --- Tuning and sweeps ---
  m.def(
      "tuning_cost",
      [](const StudyConfig& config, const ControllerSettings& settings,
         long long threads_in) {
        const int threads = ArgThreads(threads_in);
        py::gil_scoped_release release;
        return TuningCostOf(config, settings, threads);
      },
      py::arg("config"), py::arg("settings"), py::arg("threads") = 1,
      "The autotuner's cost of one candidate section under config.tuning.");
  m.def(
      "autotune",
      [](const StudyConfig& config, const std::string& controller,
         const std::filesystem::path& log, long long threads_in, bool resume) {
        const int threads = ArgThreads(threads_in);
        AutotuneOptions o;
        o.controller = controller;
        o.threads = threads;
        o.log = log;
        o.resume = resume;
        std::optional<AutotuneResult> r;
        std::string yaml;
        {
          py::gil_scoped_release release;
          r = Autotune(config, o);
          yaml = TunedConfigYaml(config, *r);
        }
        py::dict d;
        d["hand"] = r->hand;
        d["tuned"] = r->tuned;
        d["hand_cost"] = r->hand_cost;
        d["tuned_cost"] = r->tuned_cost;
        d["evaluations"] = r->evaluations;
        d["reused"] = r->reused;
        d["parameters"] = r->parameters;
        d["yaml"] = yaml;
        return d;
      },
      py::arg("config"), py::arg("controller"), py::arg("log"), py::arg("threads") = 1,
      py::arg("resume") = false,
      "NLopt over the controller's parameter space (config.tuning), every evaluation "
      "logged to `log` (CSV); returns costs, the tuned section and the tuned YAML.");
  m.def(
      "run_sweep",
      [](const std::string& yaml_text, const std::filesystem::path& folder,
         long long threads_in) {
        const int threads = ArgThreads(threads_in);
        const SweepSpec spec = ParseSweepSpec(yaml_text, "<sweep>", folder);
        std::vector<std::string> rows;
        {
          py::gil_scoped_release release;
          std::vector<std::size_t> jobs(spec.runs());
          for (std::size_t i = 0; i < jobs.size(); ++i) jobs[i] = i;
          rows = MakeThreadRunner(threads)->Run(
              jobs, [&](std::size_t i) { return SweepRow(spec, i); });
        }
        py::dict d;
        d["columns"] = SweepColumns(spec);
        d["rows"] = rows;
        d["summary"] = JsonLoads(SweepSummaryJson(spec, rows));
        return d;
      },
      py::arg("yaml_text"), py::arg("folder") = std::filesystem::path("."),
      py::arg("threads") = 1,
      "A sweep in memory: {'columns': [...], 'rows': [CSV line, ...] (results.csv's), "
      "'summary': summary.json}.");

  // --- Identification ---
  m.def("identify_lpv", &IdentifyFromArrays, py::arg("t"), py::arg("u"), py::arg("y"),
        py::arg("rho"), py::arg("order") = 2, py::arg("rho_grid") = std::vector<double>(),
        py::arg("min_segment_samples") = 50,
        py::arg("input_names") = std::vector<std::string>(),
        py::arg("output_names") = std::vector<std::string>(),
        "Black-box LPV identification from arrays (t: N, u: N × nu, y: N × ny, ρ: N): "
        "{'model': LpvModel, 'file': LpvFile, 'points': [fit per ρ]}.");
}

}  // namespace ampc::python
