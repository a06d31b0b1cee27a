#include "python_systems.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <sstream>

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "ampc/core/mpc/shooting_dynamics.h"
#include "ampc/core/systems/linearize.h"
#include "ampc/studies/controllers/controller_settings.h"
#include "ampc/studies/controllers/registry.h"

namespace ampc::python {
namespace {

// --- Errors -------------------------------------------------------------------------

std::mutex error_mutex;
std::optional<PythonCallError> first_error;

[[noreturn]] void Fail(const std::string& message, bool value_error) {
  PythonCallError e(message, value_error);
  {
    std::lock_guard<std::mutex> lock(error_mutex);
    if (!first_error) first_error = e;
  }
  throw e;
}

// The Python exception as one line: "ZeroDivisionError: division by zero" (pybind11
// appends the traceback after a blank line).
std::string ExceptionText(const py::error_already_set& e) {
  std::string text = e.what();
  const std::size_t cut = text.find("\n\nAt:");
  if (cut != std::string::npos) text.resize(cut);
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  return text;
}

std::string Repr(const py::handle& h) {
  try {
    std::string r = py::repr(h).cast<std::string>();
    if (r.size() > 60) r = r.substr(0, 57) + "...";
    return r;
  } catch (const py::error_already_set&) {
    return "<object>";
  }
}

std::string ShapeText(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    s += std::to_string(a.shape(i));
    if (a.ndim() == 1 || i + 1 < a.ndim()) s += i + 1 < a.ndim() ? ", " : ",";
  }
  return s + ")";
}

// `value` (what `call` returned) as a finite vector of `n` numbers; `where` prefixes
// the messages ("plant 'x': dynamics(x, u, p)"). The GIL is held.
Eigen::VectorXd ToVector(const py::handle& value, Eigen::Index n,
                         const std::string& where, const std::string& what = "returned") {
  if (value.is_none())
    Fail(where + " " + what + " None, expected (" + std::to_string(n) + ",)", true);
  py::array_t<double> a;
  try {
    a = py::array_t<double, py::array::forcecast>::ensure(value);
  } catch (const py::error_already_set&) {
  }
  if (!a) {
    PyErr_Clear();
    Fail(where + " " + what + " " + Repr(value) + ", not an array of numbers", true);
  }
  if (a.ndim() != 1 || a.shape(0) != n) {
    Fail(where + " " + what + " shape " + ShapeText(a) + ", expected (" +
             std::to_string(n) + ",)",
         true);
  }
  Eigen::VectorXd v(n);
  for (Eigen::Index i = 0; i < n; ++i) v(i) = a.at(i);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!std::isfinite(v(i))) {
      std::ostringstream s;
      s << where << " " << what << " a non-finite value (" << v(i) << " at index " << i
        << ")";
      Fail(s.str(), true);
    }
  }
  return v;
}

py::array_t<double> ToArray(const Eigen::VectorXd& v) {
  return py::array_t<double>(static_cast<py::ssize_t>(v.size()), v.data());
}

std::vector<std::string> StringList(const py::object& object, const std::string& where,
                                    const char* attribute, bool may_be_empty) {
  if (!py::hasattr(object, attribute)) {
    Fail(where + ": missing attribute '" + attribute + "' (a list of names)", true);
  }
  const py::object value = object.attr(attribute);
  std::vector<std::string> names;
  if (py::isinstance<py::str>(value)) {
    Fail(where + ": " + attribute + " must be a list of names, not a string", true);
  }
  try {
    for (const py::handle item : value) {
      if (!py::isinstance<py::str>(item)) {
        Fail(where + ": " + attribute + " holds " + Repr(item) + ", not a name", true);
      }
      names.push_back(item.cast<std::string>());
    }
  } catch (const py::error_already_set&) {
    Fail(where + ": " + attribute + " is " + Repr(value) + ", not a list of names", true);
  }
  if (names.empty() && !may_be_empty) {
    Fail(where + ": " + attribute + " is empty", true);
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i].empty()) Fail(where + ": " + attribute + " holds an empty name", true);
    for (std::size_t j = 0; j < i; ++j) {
      if (names[i] == names[j]) {
        Fail(where + ": " + attribute + " names '" + names[i] + "' twice", true);
      }
    }
  }
  return names;
}

// An optional method; null when absent or None. A present non-callable is an error.
PyHandle OptionalMethod(const py::object& object, const std::string& where,
                        const char* attribute, const char* signature) {
  if (!py::hasattr(object, attribute)) return nullptr;
  py::object m = object.attr(attribute);
  if (m.is_none()) return nullptr;
  if (!PyCallable_Check(m.ptr())) {
    Fail(where + ": " + attribute + " is not callable (expected a method " + signature +
             ")",
         true);
  }
  return HoldPython(std::move(m));
}

// The finite-difference step of entry z_i: central differences, truncation error
// O(h²) and rounding O(ε/h) balance near h ≈ ε^(1/3) ≈ 6e-6.
constexpr double kFdStep = 6e-6;
double FdStep(double z) { return kFdStep * std::max(1.0, std::abs(z)); }

class PythonPlant;

// F(s, u; p) by RK4 on the Python dynamics; Jacobian by central differences of F;
// the Hessian of λᵀF taken as zero (Gauss–Newton).
class PythonShooting final : public ShootingDynamics {
 public:
  PythonShooting(std::shared_ptr<const PythonPlant> plant, double interval, int substeps);
  int nx() const override;
  int nu() const override;
  double interval() const override { return interval_; }
  void Evaluate(const Eigen::VectorXd& s, const Eigen::VectorXd& u,
                const Eigen::VectorXd& p, Eigen::VectorXd* next,
                Eigen::MatrixXd* jacobian) const override;
  void WeightedHessian(const Eigen::VectorXd& s, const Eigen::VectorXd& u,
                       const Eigen::VectorXd& p, const Eigen::VectorXd& lambda,
                       Eigen::MatrixXd* hessian) const override;

 private:
  Eigen::VectorXd Step(const Eigen::VectorXd& s, const Eigen::VectorXd& u,
                       const Eigen::VectorXd& p) const;
  std::shared_ptr<const PythonPlant> plant_;
  double interval_;
  int substeps_;
};

class PythonPlant final : public Plant, public std::enable_shared_from_this<PythonPlant> {
 public:
  PythonPlant(const std::string& name, const py::object& object)
      : name_(name), where_("plant '" + name + "'") {
    object_ = HoldPython(object);
    const std::vector<std::string> states =
        StringList(object, where_, "state_names", false);
    const std::vector<std::string> inputs =
        StringList(object, where_, "input_names", false);
    const std::vector<std::string> outputs =
        StringList(object, where_, "output_names", false);
    py::dict units;
    if (py::hasattr(object, "units") && !object.attr("units").is_none()) {
      if (!py::isinstance<py::dict>(object.attr("units"))) {
        Fail(where_ + ": units must be a dict (name -> unit)", true);
      }
      units = object.attr("units");
    }
    const auto unit_of = [&](const std::string& n) {
      return units.contains(n) ? py::str(units[py::str(n)]).cast<std::string>()
                               : std::string();
    };
    for (const auto& n : states) states_.push_back({n, unit_of(n), "state"});
    for (const auto& n : inputs) inputs_.push_back({n, unit_of(n), "input"});

    // Parameters: name -> default; each may step during a run (a scenario event).
    if (!py::hasattr(object, "parameters")) {
      Fail(where_ + ": missing attribute 'parameters' (a dict name -> default)", true);
    }
    const py::object parameters = object.attr("parameters");
    if (!py::isinstance<py::dict>(parameters)) {
      Fail(where_ + ": parameters is " + Repr(parameters) +
               ", not a dict (name -> default)",
           true);
    }
    for (const auto& [key, value] : parameters.cast<py::dict>()) {
      if (!py::isinstance<py::str>(key)) {
        Fail(where_ + ": parameters has the key " + Repr(key) + ", not a name", true);
      }
      PlantParameterSpec spec;
      spec.name = key.cast<std::string>();
      try {
        spec.value = value.cast<double>();
      } catch (const py::cast_error&) {
        Fail(where_ + ": parameter '" + spec.name + "' = " + Repr(value) +
                 ", not a number",
             true);
      }
      if (!std::isfinite(spec.value)) {
        Fail(where_ + ": parameter '" + spec.name + "' is not finite", true);
      }
      spec.unit = unit_of(spec.name);
      spec.doc = "Python parameter";
      spec.steps = true;
      parameters_.push_back(spec);
      parameter_names_.push_back(spec.name);
    }

    if (!py::hasattr(object, "dynamics") ||
        !PyCallable_Check(object.attr("dynamics").ptr())) {
      Fail(where_ + ": missing method dynamics(x, u, p) -> xdot", true);
    }
    dynamics_ = HoldPython(object.attr("dynamics"));
    outputs_fn_ = OptionalMethod(object, where_, "outputs", "outputs(x, p) -> y");
    equilibrium_ =
        OptionalMethod(object, where_, "equilibrium", "equilibrium(p) -> (x, u)");
    failure_ = OptionalMethod(object, where_, "failure", "failure(x, p) -> str or None");

    for (const auto& n : outputs) {
      const auto it = std::find(states.begin(), states.end(), n);
      if (it == states.end() && !outputs_fn_) {
        Fail(where_ + ": output '" + n +
                 "' is not a state and there is no outputs(x, p) method",
             true);
      }
      if (it != states.end())
        output_states_.push_back(static_cast<int>(it - states.begin()));
      outputs_.push_back({n, it != states.end() ? unit_of(n) : unit_of(n), "output"});
    }

    const Eigen::Index nu = static_cast<Eigen::Index>(inputs_.size());
    u_min_ = Eigen::VectorXd::Constant(nu, -std::numeric_limits<double>::infinity());
    u_max_ = Eigen::VectorXd::Constant(nu, std::numeric_limits<double>::infinity());
    if (py::hasattr(object, "input_limits") && !object.attr("input_limits").is_none()) {
      const py::object limits = object.attr("input_limits");
      std::vector<std::pair<double, double>> pairs;
      try {
        pairs = limits.cast<std::vector<std::pair<double, double>>>();
      } catch (const py::cast_error&) {
        Fail(where_ + ": input_limits is " + Repr(limits) +
                 ", not a list of (low, high) pairs",
             true);
      }
      if (static_cast<Eigen::Index>(pairs.size()) != nu) {
        Fail(where_ + ": input_limits has " + std::to_string(pairs.size()) +
                 " pairs, expected one per input (" + std::to_string(nu) + ")",
             true);
      }
      for (Eigen::Index i = 0; i < nu; ++i) {
        const auto [lo, hi] = pairs[static_cast<std::size_t>(i)];
        if (std::isnan(lo) || std::isnan(hi) || !(lo < hi)) {
          Fail(
              where_ + ": input_limits of '" + inputs_[i].name + "' must have low < high",
              true);
        }
        u_min_(i) = lo;
        u_max_(i) = hi;
      }
    }
  }

  const std::string& where() const { return where_; }

  const std::string& name() const override { return name_; }
  const std::vector<PlantParameterSpec>& parameters() const override {
    return parameters_;
  }
  const std::vector<SignalSpec>& states() const override { return states_; }
  const std::vector<SignalSpec>& inputs() const override { return inputs_; }
  const std::vector<SignalSpec>& outputs() const override { return outputs_; }

  void InputLimits(const Eigen::VectorXd& /*p*/, Eigen::VectorXd* u_min,
                   Eigen::VectorXd* u_max) const override {
    *u_min = u_min_;
    *u_max = u_max_;
  }

  Eigen::VectorXd Derivative(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                             const Eigen::VectorXd& p) const override {
    CheckSizes(x, u, p, "dynamics(x, u, p)");
    py::gil_scoped_acquire gil;
    const std::string call = where_ + ": dynamics(x, u, p)";
    py::object r;
    try {
      r = (*dynamics_)(ToArray(x), ToArray(u), ParameterDict(p));
    } catch (const py::error_already_set& e) {
      Fail(call + " raised " + ExceptionText(e), false);
    }
    return ToVector(r, nx(), call);
  }

  Linearization Linearize(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                          const Eigen::VectorXd& p) const override {
    py::gil_scoped_acquire gil;  // once for the 2(nx + nu) + 1 calls
    const auto f = [&](const Eigen::VectorXd& xa, const Eigen::VectorXd& ua) {
      return Derivative(xa, ua, p);
    };
    return LinearizeFiniteDifference(f, x, u, kFdStep);
  }

  bool exact_jacobians() const override { return false; }

  Eigen::VectorXd Outputs(const Eigen::VectorXd& x,
                          const Eigen::VectorXd& p) const override {
    if (!outputs_fn_) {
      Eigen::VectorXd y(ny());
      for (int i = 0; i < ny(); ++i)
        y(i) = x(output_states_[static_cast<std::size_t>(i)]);
      return y;
    }
    CheckSizes(x, Eigen::VectorXd::Zero(nu()), p, "outputs(x, p)");
    py::gil_scoped_acquire gil;
    const std::string call = where_ + ": outputs(x, p)";
    py::object r;
    try {
      r = (*outputs_fn_)(ToArray(x), ParameterDict(p));
    } catch (const py::error_already_set& e) {
      Fail(call + " raised " + ExceptionText(e), false);
    }
    return ToVector(r, ny(), call);
  }

  Eigen::MatrixXd OutputJacobian(const Eigen::VectorXd& x,
                                 const Eigen::VectorXd& p) const override {
    Eigen::MatrixXd c = Eigen::MatrixXd::Zero(ny(), nx());
    if (!outputs_fn_) {
      for (int i = 0; i < ny(); ++i)
        c(i, output_states_[static_cast<std::size_t>(i)]) = 1.0;
      return c;
    }
    py::gil_scoped_acquire gil;
    Eigen::VectorXd xp = x;
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      const double h = FdStep(x(i));
      xp(i) = x(i) + h;
      const Eigen::VectorXd yp = Outputs(xp, p);
      xp(i) = x(i) - h;
      const Eigen::VectorXd ym = Outputs(xp, p);
      xp(i) = x(i);
      c.col(i) = (yp - ym) / (2.0 * h);
    }
    return c;
  }

  std::pair<Eigen::VectorXd, Eigen::VectorXd> Equilibrium(
      const Eigen::VectorXd& p) const override {
    CheckSizes(Eigen::VectorXd::Zero(nx()), Eigen::VectorXd::Zero(nu()), p,
               "equilibrium(p)");
    if (!equilibrium_) {
      // Without equilibrium(p), the origin, if it is one.
      const Eigen::VectorXd x = Eigen::VectorXd::Zero(nx());
      const Eigen::VectorXd u = Eigen::VectorXd::Zero(nu());
      const double residual = Derivative(x, u, p).lpNorm<Eigen::Infinity>();
      if (!(residual <= kEquilibriumTolerance)) {
        std::ostringstream s;
        s << where_ << ": no equilibrium(p) method and x = 0, u = 0 is no equilibrium "
          << "(max |dynamics(0, 0, p)| = " << residual << "): define equilibrium(p)";
        throw std::invalid_argument(s.str());
      }
      return {x, u};
    }
    py::gil_scoped_acquire gil;
    const std::string call = where_ + ": equilibrium(p)";
    py::object r;
    try {
      r = (*equilibrium_)(ParameterDict(p));
    } catch (const py::error_already_set& e) {
      Fail(call + " raised " + ExceptionText(e), false);
    }
    py::tuple pair;
    try {
      pair = r.cast<py::tuple>();
    } catch (const py::cast_error&) {
    }
    if (!pair || pair.size() != 2) {
      Fail(call + " returned " + Repr(r) + ", expected a pair (x, u)", true);
    }
    return {ToVector(pair[0], nx(), call, "returned x of"),
            ToVector(pair[1], nu(), call, "returned u of")};
  }

  std::string Failure(const Eigen::VectorXd& x, const Eigen::VectorXd& p) const override {
    if (!x.allFinite()) return "non-finite state";
    if (!failure_) return "";
    py::gil_scoped_acquire gil;
    const std::string call = where_ + ": failure(x, p)";
    py::object r;
    try {
      r = (*failure_)(ToArray(x), ParameterDict(p));
    } catch (const py::error_already_set& e) {
      Fail(call + " raised " + ExceptionText(e), false);
    }
    if (r.is_none()) return "";
    if (!py::isinstance<py::str>(r)) {
      Fail(call + " returned " + Repr(r) + ", expected a str or None", true);
    }
    return r.cast<std::string>();
  }

  std::shared_ptr<const ShootingDynamics> Shooting(double interval,
                                                   int substeps) const override {
    return std::make_shared<PythonShooting>(shared_from_this(), interval, substeps);
  }

  // p as the dict Python methods take (name -> value).
  py::dict ParameterDict(const Eigen::VectorXd& p) const {
    py::dict d;
    for (std::size_t i = 0; i < parameter_names_.size(); ++i) {
      d[py::str(parameter_names_[i])] = p(static_cast<Eigen::Index>(i));
    }
    return d;
  }

 private:
  static constexpr double kEquilibriumTolerance = 1e-9;

  void CheckSizes(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                  const Eigen::VectorXd& p, const char* call) const {
    if (x.size() != nx() || u.size() != nu() ||
        p.size() != static_cast<Eigen::Index>(parameters_.size())) {
      throw std::invalid_argument(
          where_ + ": " + call + " called with x of " + std::to_string(x.size()) +
          ", u of " + std::to_string(u.size()) + ", p of " + std::to_string(p.size()) +
          " (expected " + std::to_string(nx()) + ", " + std::to_string(nu()) + ", " +
          std::to_string(parameters_.size()) + ")");
    }
  }

  std::string name_;
  std::string where_;
  PyHandle object_;
  PyHandle dynamics_, outputs_fn_, equilibrium_, failure_;
  std::vector<PlantParameterSpec> parameters_;
  std::vector<std::string> parameter_names_;
  std::vector<SignalSpec> states_, inputs_, outputs_;
  std::vector<int> output_states_;
  Eigen::VectorXd u_min_, u_max_;
};

PythonShooting::PythonShooting(std::shared_ptr<const PythonPlant> plant, double interval,
                               int substeps)
    : plant_(std::move(plant)), interval_(interval), substeps_(substeps) {
  if (!(interval > 0.0) || !std::isfinite(interval) || substeps < 1) {
    throw std::invalid_argument(plant_->where() +
                                ": shooting model needs interval > 0 and substeps >= 1");
  }
}

int PythonShooting::nx() const { return plant_->nx(); }
int PythonShooting::nu() const { return plant_->nu(); }

Eigen::VectorXd PythonShooting::Step(const Eigen::VectorXd& s, const Eigen::VectorXd& u,
                                     const Eigen::VectorXd& p) const {
  const double dt = interval_ / substeps_;
  Eigen::VectorXd x = s;
  for (int i = 0; i < substeps_; ++i) {
    const Eigen::VectorXd k1 = plant_->Derivative(x, u, p);
    const Eigen::VectorXd k2 = plant_->Derivative(x + 0.5 * dt * k1, u, p);
    const Eigen::VectorXd k3 = plant_->Derivative(x + 0.5 * dt * k2, u, p);
    const Eigen::VectorXd k4 = plant_->Derivative(x + dt * k3, u, p);
    x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return x;
}

void PythonShooting::Evaluate(const Eigen::VectorXd& s, const Eigen::VectorXd& u,
                              const Eigen::VectorXd& p, Eigen::VectorXd* next,
                              Eigen::MatrixXd* jacobian) const {
  py::gil_scoped_acquire gil;
  *next = Step(s, u, p);
  if (jacobian == nullptr) return;
  const Eigen::Index nx = s.size();
  const Eigen::Index nz = nx + u.size();
  jacobian->resize(nx, nz);
  Eigen::VectorXd z(nz);
  z << s, u;
  for (Eigen::Index i = 0; i < nz; ++i) {
    const double h = FdStep(z(i));
    Eigen::VectorXd zp = z;
    zp(i) = z(i) + h;
    const Eigen::VectorXd fp = Step(zp.head(nx), zp.tail(u.size()), p);
    zp(i) = z(i) - h;
    const Eigen::VectorXd fm = Step(zp.head(nx), zp.tail(u.size()), p);
    jacobian->col(i) = (fp - fm) / (2.0 * h);
  }
}

void PythonShooting::WeightedHessian(const Eigen::VectorXd& s, const Eigen::VectorXd& u,
                                     const Eigen::VectorXd& /*p*/,
                                     const Eigen::VectorXd& /*lambda*/,
                                     Eigen::MatrixXd* hessian) const {
  hessian->setZero(s.size() + u.size(), s.size() + u.size());
}

// --- Controllers --------------------------------------------------------------------

class PythonController final : public SystemController {
 public:
  PythonController(const std::string& name, const SystemContext& context,
                   py::object object)
      : name_(name),
        where_("controller '" + name + "'"),
        ny_(context.plant->ny()),
        nu_(context.plant->nu()) {
    for (const char* method : {"reset", "step"}) {
      if (!py::hasattr(object, method) || !PyCallable_Check(object.attr(method).ptr())) {
        Fail(where_ + ": the factory's object " + Repr(object) + " has no method " +
                 method +
                 (std::string(method) == "step" ? "(t, y, r, scheduling) -> u" : "()"),
             true);
      }
    }
    reset_ = HoldPython(object.attr("reset"));
    step_ = HoldPython(object.attr("step"));
    object_ = HoldPython(std::move(object));
    output_.u = context.u_eq;
  }

  std::string_view name() const override { return name_; }

  const SystemControlOutput& Step(double t, const Eigen::VectorXd& y,
                                  const Eigen::VectorXd& r,
                                  const Eigen::VectorXd& scheduling) override {
    py::gil_scoped_acquire gil;
    const std::string call = where_ + ": step(t, y, r, scheduling)";
    py::object u;
    try {
      u = (*step_)(t, ToArray(y), ToArray(r), ToArray(scheduling));
    } catch (const py::error_already_set& e) {
      Fail(call + " raised " + ExceptionText(e), false);
    }
    output_.u = ToVector(u, nu_, call);
    return output_;
  }

  void Reset() override {
    py::gil_scoped_acquire gil;
    try {
      (*reset_)();
    } catch (const py::error_already_set& e) {
      Fail(where_ + ": reset() raised " + ExceptionText(e), false);
    }
  }

 private:
  std::string name_;
  std::string where_;
  int ny_, nu_;
  PyHandle object_, reset_, step_;
  SystemControlOutput output_;
};

}  // namespace

void ClearPythonCallErrors() {
  std::lock_guard<std::mutex> lock(error_mutex);
  first_error.reset();
}

std::optional<PythonCallError> FirstPythonCallError() {
  std::lock_guard<std::mutex> lock(error_mutex);
  return first_error;
}

PyHandle HoldPython(py::object object) {
  return PyHandle(new py::object(std::move(object)), [](py::object* o) {
#if PY_VERSION_HEX >= 0x030D0000
    const bool finalizing = Py_IsFinalizing();
#else
    const bool finalizing = _Py_IsFinalizing();
#endif
    if (!Py_IsInitialized() || finalizing) {
      // After the interpreter: the reference can no longer be dropped; leave it.
      o->release();
      delete o;
      return;
    }
    py::gil_scoped_acquire gil;
    delete o;
  });
}

std::shared_ptr<const Plant> MakePythonPlant(const std::string& name,
                                             const py::object& object) {
  auto plant = std::make_shared<PythonPlant>(name, object);
  // A first call of each method at the default parameters: shapes are checked now.
  const Eigen::VectorXd p = plant->DefaultParameters();
  const auto [x, u] = plant->Equilibrium(p);
  (void)plant->Derivative(x, u, p);
  (void)plant->Outputs(x, p);
  (void)plant->Failure(x, p);
  return plant;
}

std::unique_ptr<SystemController> MakePythonController(const std::string& name,
                                                       const PyHandle& factory,
                                                       const SystemContext& context,
                                                       py::dict settings) {
  const std::string where = "controller '" + name + "'";
  py::object object;
  try {
    object = (*factory)(context.plant->name(), settings);
  } catch (const py::error_already_set& e) {
    Fail(where + ": factory(plant_name, settings) raised " + ExceptionText(e), false);
  }
  return std::make_unique<PythonController>(name, context, std::move(object));
}

}  // namespace ampc::python
