// Any plant from Python: the plant table (plants, plant_info, plant_derivative,
// plant_linearization, simulate_plant), plants and controllers written in Python
// (register_plant, register_controller: rows of the toolkit's tables, python_systems.h),
// and run_study on a dict of the `ampc study run` file's form.

#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "ampc/models/plants/plant.h"
#include "ampc/models/plants/plant_simulation.h"
#include "ampc/studies/controllers/controller_settings.h"
#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/system_study.h"
#include "ampc/studies/sweeps/job_runner.h"
#include "ampc/studies/sweeps/system_sweep.h"
#include "ampc/studies/tuning/system_tuning.h"
#include "bindings_internal.h"
#include "python_systems.h"

namespace ampc::python {
namespace {

// The rows registered from Python (a Python name may be registered again; no other).
std::set<std::string>& PythonPlantNames() {
  static std::set<std::string> names;
  return names;
}
std::set<std::string>& PythonControllerNames() {
  static std::set<std::string> names;
  return names;
}

std::shared_ptr<const Plant> PlantNamed(const std::string& name,
                                        const std::string& fidelity) {
  return GetPlant(name, fidelity, "name");
}

// A dict of parameter values (name -> value; None: the defaults) as p.
Eigen::VectorXd ParametersOf(const Plant& plant, const py::object& values) {
  std::vector<std::pair<std::string, double>> pairs;
  if (!values.is_none()) {
    if (!py::isinstance<py::dict>(values)) {
      throw py::value_error("p: a dict (parameter name -> value) or None");
    }
    for (const auto& [k, v] : values.cast<py::dict>()) {
      pairs.emplace_back(py::str(k).cast<std::string>(), v.cast<double>());
    }
  }
  return PlantParametersFrom(plant, pairs, "<p>", "p");
}

void CheckLength(const Eigen::VectorXd& v, int n, const char* what, const Plant& plant,
                 const char* of) {
  if (v.size() != n) {
    throw py::value_error(std::string(what) + ": " + std::to_string(v.size()) +
                          " entries, plant '" + plant.name() + "' has " +
                          std::to_string(n) + " " + of);
  }
}

py::list SignalList(const std::vector<SignalSpec>& signals) {
  py::list out;
  for (const SignalSpec& s : signals) {
    py::dict d;
    d["name"] = s.name;
    d["unit"] = s.unit;
    d["doc"] = s.doc;
    out.append(d);
  }
  return out;
}

py::dict PlantInfo(const std::string& name, const std::string& fidelity) {
  const auto plant = PlantNamed(name, fidelity);
  const auto row = FindPlant(name);
  py::dict d;
  d["name"] = plant->name();
  d["description"] = row ? row->description : std::string();
  d["source"] = row ? row->source : std::string();
  d["fidelities"] = row ? row->fidelities : std::vector<std::string>();
  d["python"] = PythonPlantNames().count(name) > 0;
  d["exact_jacobians"] = plant->exact_jacobians();
  d["state_names"] = [&] {
    std::vector<std::string> v;
    for (const auto& s : plant->states()) v.push_back(s.name);
    return v;
  }();
  d["input_names"] = [&] {
    std::vector<std::string> v;
    for (const auto& s : plant->inputs()) v.push_back(s.name);
    return v;
  }();
  d["output_names"] = [&] {
    std::vector<std::string> v;
    for (const auto& s : plant->outputs()) v.push_back(s.name);
    return v;
  }();
  d["states"] = SignalList(plant->states());
  d["inputs"] = SignalList(plant->inputs());
  d["outputs"] = SignalList(plant->outputs());
  py::list parameters;
  py::dict defaults;
  for (const PlantParameterSpec& p : plant->parameters()) {
    py::dict e;
    e["name"] = p.name;
    e["default"] = p.value;
    e["unit"] = p.unit;
    e["doc"] = p.doc;
    e["min"] = p.min;
    e["max"] = p.max;
    e["min_exclusive"] = p.min_exclusive;
    e["steps"] = p.steps;
    parameters.append(e);
    defaults[py::str(p.name)] = p.value;
  }
  d["parameters"] = parameters;
  d["defaults"] = defaults;
  const Eigen::VectorXd p0 = plant->DefaultParameters();
  Eigen::VectorXd lo, hi;
  plant->InputLimits(p0, &lo, &hi);
  std::vector<std::pair<double, double>> limits;
  for (Eigen::Index i = 0; i < lo.size(); ++i) limits.emplace_back(lo(i), hi(i));
  d["input_limits"] = limits;
  try {
    const auto [x, u] = plant->Equilibrium(p0);
    d["equilibrium"] = py::make_tuple(x, u);
  } catch (const std::invalid_argument&) {
    d["equilibrium"] = py::none();
  }
  return d;
}

// --- Python controller rows ---------------------------------------------------------

SettingSpec SpecOf(const std::string& controller, const std::string& key,
                   const py::handle& value) {
  const std::string where =
      "register_controller('" + controller + "'): settings['" + key + "']";
  if (py::isinstance<py::bool_>(value)) {
    return FlagSetting(key, value.cast<bool>(), "Python setting (flag)");
  }
  if (py::isinstance<py::str>(value)) {
    return TextSetting(key, value.cast<std::string>(), {}, "Python setting (text)");
  }
  if (py::isinstance<py::float_>(value) || py::isinstance<py::int_>(value)) {
    const double v = value.cast<double>();
    if (!std::isfinite(v)) throw py::value_error(where + ": not finite");
    return NumberSetting(key, v, "Python setting");
  }
  if (py::isinstance<py::tuple>(value) || py::isinstance<py::list>(value)) {
    const py::sequence seq = value.cast<py::sequence>();
    const std::size_t n = seq.size();
    bool log_scale = false;
    if (n == 4) {
      if (!py::isinstance<py::str>(seq[3]) || seq[3].cast<std::string>() != "log") {
        throw py::value_error(where + ": the fourth entry may only be \"log\"");
      }
      log_scale = true;
    } else if (n != 3) {
      throw py::value_error(where +
                            ": a number, or (default, low, high[, \"log\"]), not " +
                            py::repr(value).cast<std::string>());
    }
    double d = 0, lo = 0, hi = 0;
    try {
      d = seq[0].cast<double>();
      lo = seq[1].cast<double>();
      hi = seq[2].cast<double>();
    } catch (const py::cast_error&) {
      throw py::value_error(where + ": (default, low, high) must be numbers");
    }
    if (!(lo <= d && d <= hi) || !std::isfinite(lo) || !std::isfinite(hi)) {
      throw py::value_error(where + ": needs finite low <= default <= high");
    }
    if (log_scale && !(lo > 0)) throw py::value_error(where + ": \"log\" needs low > 0");
    return NumberSetting(key, d, "Python setting (tuned)").Search(lo, hi, log_scale);
  }
  throw py::value_error(where +
                        ": a number, a flag, a word or (default, low, high), not " +
                        py::repr(value).cast<std::string>());
}

py::object SettingValue(const ControllerSettings& s, const SettingSpec& spec) {
  switch (spec.kind) {
    case SettingKind::kNumber:
      return py::float_(s.Number(spec.key));
    case SettingKind::kInteger:
      return py::int_(s.Integer(spec.key));
    case SettingKind::kFlag:
      return py::bool_(s.Flag(spec.key));
    case SettingKind::kText:
      return py::str(s.Text(spec.key));
    case SettingKind::kNumbers:
      return py::cast(s.Numbers(spec.key));
  }
  return py::none();
}

py::dict ContextDict(const SystemContext& c) {
  py::dict d;
  d["plant"] = c.plant->name();
  d["ts"] = c.ts;
  py::dict p;
  for (std::size_t i = 0; i < c.plant->parameters().size(); ++i) {
    p[py::str(c.plant->parameters()[i].name)] =
        c.parameters(static_cast<Eigen::Index>(i));
  }
  d["parameters"] = p;
  d["scheduling_names"] = c.scheduling_names;
  d["x_eq"] = c.x_eq;
  d["u_eq"] = c.u_eq;
  Eigen::VectorXd lo, hi;
  c.plant->InputLimits(c.parameters, &lo, &hi);
  d["u_min"] = lo;
  d["u_max"] = hi;
  return d;
}

void RegisterPythonController(const std::string& name, const py::object& factory,
                              const py::object& settings, const std::string& label,
                              const std::string& description) {
  if (name.empty()) throw py::value_error("register_controller: the name is empty");
  if (FindController(name) && PythonControllerNames().count(name) == 0) {
    throw py::value_error("register_controller: '" + name +
                          "' is a controller of the toolkit; choose another name");
  }
  if (!PyCallable_Check(factory.ptr())) {
    throw py::value_error("register_controller('" + name +
                          "'): factory must be callable: factory(plant_name, settings)");
  }
  ControllerDefinition d;
  d.name = name;
  d.label = label.empty() ? name : label;
  d.description = description.empty() ? "Python controller" : description;
  if (!settings.is_none()) {
    if (!py::isinstance<py::dict>(settings)) {
      throw py::value_error("register_controller('" + name +
                            "'): settings must be a dict (key -> default or "
                            "(default, low, high))");
    }
    for (const auto& [k, v] : settings.cast<py::dict>()) {
      const std::string key = py::str(k).cast<std::string>();
      if (key == "context") {
        throw py::value_error("register_controller('" + name +
                              "'): 'context' is reserved (the design context)");
      }
      d.settings.push_back(SpecOf(name, key, v));
    }
  }
  // No `build`: a Python controller runs on the plants of the plant table only.
  const PyHandle held = HoldPython(factory);
  d.build_system = [name, held](
                       const ControllerSettings& s,
                       const SystemContext& c) -> std::unique_ptr<SystemController> {
    py::gil_scoped_acquire gil;
    py::dict dict;
    for (const SettingSpec& spec : s.definition().settings) {
      dict[py::str(spec.key)] = SettingValue(s, spec);
    }
    dict["context"] = ContextDict(c);
    return MakePythonController(name, held, c, dict);
  };
  ReplaceController(std::move(d));
  PythonControllerNames().insert(name);
}

void RegisterPythonPlant(const std::string& name, const py::object& object) {
  if (name.empty()) throw py::value_error("register_plant: the name is empty");
  if (FindPlant(name) && PythonPlantNames().count(name) == 0) {
    throw py::value_error("register_plant: '" + name +
                          "' is a plant of the toolkit; choose another name");
  }
  const std::shared_ptr<const Plant> plant = MakePythonPlant(name, object);
  PlantDefinition d;
  d.name = name;
  d.description = py::hasattr(object, "description")
                      ? py::str(object.attr("description")).cast<std::string>()
                      : "Python plant";
  d.source = "Python (ampc.register_plant)";
  d.build = [plant, name](const std::string& fidelity) {
    if (!fidelity.empty()) {
      throw std::invalid_argument("plant '" + name + "' has no fidelity '" + fidelity +
                                  "' (a Python plant has one)");
    }
    return plant;
  };
  ReplacePlant(std::move(d));
  PythonPlantNames().insert(name);
}

// --- run_study on a dict ------------------------------------------------------------

py::dict MetricsDict(const SystemMetrics& m) {
  py::dict d;
  py::dict iae, ise, mae;
  for (std::size_t i = 0; i < m.outputs.size(); ++i) {
    iae[py::str(m.outputs[i])] = m.iae[i];
    ise[py::str(m.outputs[i])] = m.ise[i];
    mae[py::str(m.outputs[i])] = m.mae[i];
  }
  d["iae"] = iae;
  d["ise"] = ise;
  d["mae"] = mae;
  d["iae_total"] = m.iae_total;
  d["isci"] = m.isci;
  d["failed"] = m.failed;
  d["failed_at"] = m.failed_at;
  d["failure"] = m.failure;
  d["diverged"] = m.diverged;
  d["diverged_at"] = m.diverged_at;
  d["divergence"] = m.divergence;
  d["peak_u"] = m.peak_u;
  d["saturation_fraction"] = m.saturation_fraction;
  py::dict settling;
  for (const auto& [k, v] : m.settling_s) settling[py::str(k)] = v;
  d["settling_s"] = settling;
  d["samples"] = m.samples;
  d["qp_steps"] = m.qp_steps;
  d["fallbacks"] = m.fallbacks;
  d["qp_time_median_us"] = m.qp_time_median_us;
  d["qp_time_p99_us"] = m.qp_time_p99_us;
  d["qp_time_max_us"] = m.qp_time_max_us;
  d["error"] = m.error;
  return d;
}

py::dict TraceDict(const SystemRunResult& run) {
  const auto n = static_cast<Eigen::Index>(run.rows.size());
  const auto matrix = [&](auto member) {
    const Eigen::Index cols = n > 0 ? (run.rows[0].*member).size() : 0;
    Eigen::MatrixXd a(n, cols);
    for (Eigen::Index k = 0; k < n; ++k) {
      a.row(k) = (run.rows[static_cast<std::size_t>(k)].*member).transpose();
    }
    return a;
  };
  Eigen::VectorXd t(n);
  for (Eigen::Index k = 0; k < n; ++k) t(k) = run.rows[static_cast<std::size_t>(k)].t;
  py::dict d;
  d["t"] = t;
  d["x"] = matrix(&SystemRow::x);
  d["y"] = matrix(&SystemRow::y);
  d["y_meas"] = matrix(&SystemRow::y_meas);
  d["r"] = matrix(&SystemRow::r);
  d["u"] = matrix(&SystemRow::u);
  d["scheduling"] = matrix(&SystemRow::scheduling);
  return d;
}

[[noreturn]] void RaisePythonCallError(const PythonCallError& e) {
  if (e.value_error()) throw py::value_error(e.what());
  throw std::runtime_error(e.what());
}

// The dict as JSON text (YAML's subset that the study files' reader takes).
std::string ConfigText(const py::dict& config) {
  const py::module_ json = py::module_::import("json");
  const py::cpp_function to_list([](const py::object& o) -> py::object {
    if (py::hasattr(o, "tolist")) return o.attr("tolist")();
    throw py::type_error("run_study: " + py::repr(o).cast<std::string>() +
                         " is not a number, text, list or dict");
  });
  return json.attr("dumps")(config, py::arg("default") = to_list).cast<std::string>();
}

py::dict AutotuneDict(const py::dict& config, const std::string& controller,
                      const std::filesystem::path& log, long long threads_in,
                      bool resume) {
  const int threads = ArgThreads(threads_in);
  const SystemTuningConfig parsed = ParseSystemTuningConfig(ConfigText(config), "<dict>");
  AutotuneOptions o;
  o.controller = controller;
  o.threads = threads;
  o.log = log;
  o.resume = resume;
  ClearPythonCallErrors();
  std::optional<AutotuneResult> r;
  std::string yaml;
  try {
    py::gil_scoped_release release;
    r = AutotuneSystem(parsed, o);
    yaml = TunedSystemConfigYaml(parsed, *r);
  } catch (const std::exception&) {
    if (auto e = FirstPythonCallError()) RaisePythonCallError(*e);
    throw;
  }
  if (auto e = FirstPythonCallError()) RaisePythonCallError(*e);
  py::dict d;
  d["hand"] = r->hand;
  d["tuned"] = r->tuned;
  d["hand_cost"] = r->hand_cost;
  d["tuned_cost"] = r->tuned_cost;
  d["evaluations"] = r->evaluations;
  d["parameters"] = r->parameters;
  d["yaml"] = yaml;
  return d;
}

py::dict SweepDict(const py::dict& config, const std::filesystem::path& folder,
                   long long threads_in) {
  const int threads = ArgThreads(threads_in);
  const SystemSweepSpec spec = ParseSystemSweepSpec(ConfigText(config), "<dict>", folder);
  const SweepTable table = SystemSweepTable(spec);
  ClearPythonCallErrors();
  std::vector<std::string> rows;
  try {
    py::gil_scoped_release release;
    std::vector<std::size_t> jobs(table.runs);
    for (std::size_t i = 0; i < jobs.size(); ++i) jobs[i] = i;
    rows =
        MakeThreadRunner(threads)->Run(jobs, [&](std::size_t i) { return table.row(i); });
  } catch (const std::exception&) {
    if (auto e = FirstPythonCallError()) RaisePythonCallError(*e);
    throw;
  }
  if (auto e = FirstPythonCallError()) RaisePythonCallError(*e);
  py::dict d;
  d["columns"] = table.columns;
  d["rows"] = rows;
  d["summary"] = py::module_::import("json").attr("loads")(table.summary(rows));
  return d;
}

py::dict RunStudyDict(const py::dict& config, long long threads_in, bool traces) {
  const int threads = ArgThreads(threads_in);
  const SystemStudyConfig parsed = ParseSystemStudyConfig(ConfigText(config), "<dict>");
  ClearPythonCallErrors();
  SystemStudyResult result;
  try {
    py::gil_scoped_release release;
    result = RunSystemStudy(parsed, threads);
  } catch (const std::exception&) {
    if (auto e = FirstPythonCallError()) RaisePythonCallError(*e);
    throw;
  }
  if (auto e = FirstPythonCallError()) RaisePythonCallError(*e);
  py::dict metrics;
  py::dict trace_dict;
  for (const SystemControllerResult& c : result.results) {
    py::list per_seed;
    py::list per_seed_traces;
    for (const SystemRunResult& r : c.runs) {
      py::dict m = MetricsDict(r.metrics);
      m["wall_time_s"] = r.wall_time_s;
      per_seed.append(m);
      if (traces) per_seed_traces.append(TraceDict(r));
    }
    metrics[py::str(c.controller)] = per_seed;
    if (traces) trace_dict[py::str(c.controller)] = per_seed_traces;
  }
  py::dict d;
  d["plant"] = result.config.plant_name;
  d["seeds"] = result.config.seeds;
  d["metrics"] = metrics;
  if (traces) d["traces"] = trace_dict;
  return d;
}

}  // namespace

void BindSystems(py::module_& m) {
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const PythonCallError& e) {
      PyErr_SetString(e.value_error() ? PyExc_ValueError : PyExc_RuntimeError, e.what());
    }
  });

  // --- The plant table ---
  m.def("plants", &RegisteredPlants,
        "Every plant of the plant table: the built-in rows, then registered ones.");
  m.def("plant_info", &PlantInfo, py::arg("name"), py::arg("fidelity") = "",
        "A plant's row: description, source, fidelities, states, inputs and outputs "
        "(name, unit, doc), parameters (default, unit, bounds, steps), 'defaults' "
        "(name -> value), input limits, the equilibrium at the defaults (x, u) or None.");
  m.def(
      "plant_derivative",
      [](const std::string& name, const py::object& x_in, const py::object& u_in,
         const py::object& p, const std::string& fidelity) {
        const auto plant = PlantNamed(name, fidelity);
        const Eigen::VectorXd x = ArgVector(x_in, "x");
        const Eigen::VectorXd u = ArgVector(u_in, "u");
        CheckLength(x, plant->nx(), "x", *plant, "states");
        CheckLength(u, plant->nu(), "u", *plant, "inputs");
        return Eigen::VectorXd(plant->Derivative(x, u, ParametersOf(*plant, p)));
      },
      py::arg("name"), py::arg("x"), py::arg("u"), py::arg("p") = py::none(),
      py::arg("fidelity") = "",
      "xdot = f(x, u; p) of a plant (p: dict of parameter values, the rest default).");
  m.def(
      "plant_equilibrium",
      [](const std::string& name, const py::object& p, const std::string& fidelity) {
        const auto plant = PlantNamed(name, fidelity);
        const auto [x, u] = plant->Equilibrium(ParametersOf(*plant, p));
        return py::make_tuple(x, u);
      },
      py::arg("name"), py::arg("p") = py::none(), py::arg("fidelity") = "",
      "The plant's equilibrium (x, u) at p.");
  m.def(
      "plant_linearization",
      [](const std::string& name, const py::object& x, const py::object& u,
         const py::object& p, const std::string& fidelity) {
        const auto plant = PlantNamed(name, fidelity);
        const Eigen::VectorXd pv = ParametersOf(*plant, p);
        Eigen::VectorXd xv, uv;
        if (x.is_none() || u.is_none()) std::tie(xv, uv) = plant->Equilibrium(pv);
        if (!x.is_none()) xv = ArgVector(x, "x");
        if (!u.is_none()) uv = ArgVector(u, "u");
        CheckLength(xv, plant->nx(), "x", *plant, "states");
        CheckLength(uv, plant->nu(), "u", *plant, "inputs");
        const Linearization lin = plant->Linearize(xv, uv, pv);
        py::dict d;
        d["A"] = lin.A;
        d["B"] = lin.B;
        d["f0"] = lin.f0;
        d["C"] = plant->OutputJacobian(xv, pv);
        d["exact"] = plant->exact_jacobians();
        return d;
      },
      py::arg("name"), py::arg("x") = py::none(), py::arg("u") = py::none(),
      py::arg("p") = py::none(), py::arg("fidelity") = "",
      "The Jacobians at (x, u; p) (default: the equilibrium): {'A', 'B', 'f0', 'C', "
      "'exact'} (exact: AutoDiff; else central finite differences).");

  m.def(
      "simulate_plant",
      [](const std::string& name, const py::object& x0_in, const py::object& u_in,
         double ts, double dt, const py::object& p, const std::string& fidelity) {
        const auto plant = PlantNamed(name, fidelity);
        const Eigen::VectorXd x0 = ArgVector(x0_in, "x0");
        const Eigen::MatrixXd u = ArgMatrix(u_in, "u");
        ArgFinite(ts, "ts");
        ArgFinite(dt, "dt");
        CheckLength(x0, plant->nx(), "x0", *plant, "states");
        if (u.cols() != plant->nu()) {
          throw py::value_error("u: " + std::to_string(u.cols()) + " columns, plant '" +
                                name + "' has " + std::to_string(plant->nu()) +
                                " inputs (u: one row per sample)");
        }
        std::vector<Eigen::VectorXd> held;
        for (Eigen::Index k = 0; k < u.rows(); ++k)
          held.emplace_back(u.row(k).transpose());
        const Eigen::VectorXd pv = ParametersOf(*plant, p);
        std::vector<Eigen::VectorXd> xs;
        {
          py::gil_scoped_release release;  // a Python plant takes it back per call
          xs = SimulatePlant(*plant, x0, held, pv, ts, dt);
        }
        Eigen::MatrixXd out(static_cast<Eigen::Index>(xs.size()), plant->nx());
        for (std::size_t k = 0; k < xs.size(); ++k) {
          out.row(static_cast<Eigen::Index>(k)) = xs[k].transpose();
        }
        return out;
      },
      py::arg("name"), py::arg("x0"), py::arg("u"), py::arg("ts"), py::arg("dt"),
      py::arg("p") = py::none(), py::arg("fidelity") = "",
      "The toolkit's RK4 on a held input sequence: u (N x nu), row k held over "
      "[k ts, (k+1) ts], each sample in ceil(ts/dt) equal steps; returns the states at "
      "0, ts, ..., N ts ((N+1) x nx).");

  // --- Python rows ---
  m.def("register_plant", &RegisterPythonPlant, py::arg("name"), py::arg("plant"),
        "Adds (or replaces) the plant `name`: an object with parameters (dict name -> "
        "default), state_names, input_names, output_names, dynamics(x, u, p) -> xdot and "
        "optionally input_limits, equilibrium(p) -> (x, u), outputs(x, p) -> y, "
        "failure(x, p) -> str or None, units (dict name -> unit). Jacobians by central "
        "finite differences.");
  m.def("register_controller", &RegisterPythonController, py::arg("name"),
        py::arg("factory"), py::arg("settings") = py::none(), py::arg("label") = "",
        py::arg("description") = "",
        "Adds (or replaces) the controller `name` for any plant: factory(plant_name, "
        "settings) returns an object with reset() and step(t, y, r, scheduling) -> u. "
        "settings: dict key -> default, or (default, low, high[, 'log']) to tune it.");

  // --- A study on any plant (after the robot's run_study: an overload on a dict) ---
  m.def(
      "autotune", &AutotuneDict, py::arg("config"), py::arg("controller"), py::arg("log"),
      py::arg("threads") = 1, py::arg("resume") = false,
      "Autotuning on any plant from a dict of the tuning file's form (a study dict with "
      "a tuning: section): {'hand', 'tuned' (sections), 'hand_cost', 'tuned_cost', "
      "'evaluations', 'parameters', 'yaml' (the tuned study)}; every evaluation logged "
      "to `log` (CSV).");
  m.def("run_sweep", &SweepDict, py::arg("config"), py::arg("folder") = "",
        py::arg("threads") = 1,
        "A sweep on any plant from a dict of the sweep file's form (an any-plant study "
        "with grid: and monte_carlo:; `folder` resolves a base: file): {'columns', "
        "'rows' (results.csv's lines), 'summary'} as run_sweep on the robot returns.");
  m.def("run_study", &RunStudyDict, py::arg("config"), py::arg("threads") = 1,
        py::arg("traces") = false,
        "A study on any plant from a dict of the `ampc study run` file's form (plant, "
        "controllers, their sections, scenario, seeds): {'plant', 'seeds', 'metrics': "
        "{controller: [metrics per seed]}, 'traces': {controller: [{'t', 'x', 'y', "
        "'y_meas', 'r', 'u', 'scheduling'} per seed]} (traces=True)}.");
}

}  // namespace ampc::python
