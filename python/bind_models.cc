// models/: the robot's parameters, the three fidelities simulated one control sample at
// a time, and their linearization at upright (local models, the LPV grid).

#include <cmath>
#include <string>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/operators.h>
#include <pybind11/stl.h>

#include "ampc/common/held_schedule.h"
#include "ampc/models/plant_parameters.h"
#include "ampc/models/plant_simulator.h"
#include "ampc/models/robot_linearization.h"
#include "ampc/models/robot_models.h"
#include "bindings_internal.h"

namespace ampc::python {
namespace {

// [[t, value], ...] (held between points) or a single number (constant), finite; the
// errors name the argument `name`.
HeldSchedule ToSchedule(const py::object& o, const std::string& name) {
  if (py::isinstance<py::float_>(o) || py::isinstance<py::int_>(o)) {
    return HeldSchedule::Constant(ArgFinite(o.cast<double>(), name));
  }
  if (o.is_none() || py::isinstance<py::str>(o) || !py::isinstance<py::iterable>(o)) {
    throw py::type_error(name + ": a number or a list of [t, value] pairs, not " +
                         py::repr(o).cast<std::string>());
  }
  HeldSchedule s;
  for (const py::handle& p : o) {
    const Eigen::VectorXd pair = ArgVector(p, name + " (a [t, value] pair)");
    if (pair.size() != 2) {
      throw py::value_error(name + ": a number or a list of [t, value] pairs");
    }
    s.points.emplace_back(pair(0), pair(1));
  }
  s.Validate(name);
  return s;
}

JointState InitialState(const PlantParameters& p,
                        const std::vector<double>& initial_deg) {
  const int n = p.num_links();
  JointState s{Eigen::VectorXd::Zero(1 + n), Eigen::VectorXd::Zero(1 + n)};
  if (initial_deg.empty()) return s;
  if (static_cast<int>(initial_deg.size()) != n) {
    throw py::value_error("initial_deg: " + std::to_string(initial_deg.size()) +
                          " angles given, the plant has " + std::to_string(n) + " links");
  }
  for (int i = 0; i < n; ++i) {
    s.q(1 + i) = ArgFinite(initial_deg[i], "initial_deg") * M_PI / 180.0;
  }
  return s;
}

py::dict SampleDict(const PlantSample& s) {
  py::dict d;
  d["t"] = s.t;
  d["q"] = s.joints.q;
  d["qd"] = s.joints.qd;
  d["theta_cog"] = s.theta_cog;
  d["payload"] = s.payload;
  return d;
}

// Open-loop run: torque constant or a (t, u) table held between samples. The columns of
// the trace CSV as numpy arrays.
py::dict Simulate(const std::string& plant, const PlantParameters& params,
                  double duration, const py::object& torque, const py::object& payload,
                  const std::vector<double>& initial_deg, double ts, double dt,
                  const std::string& integrator) {
  SimulatorSettings settings;
  settings.plant = ParsePlantFidelity(plant);
  settings.integrator = ParseIntegratorKind(integrator);
  settings.ts = ts;
  settings.dt = dt;
  settings.noise.sigma_x = 0.0;
  settings.noise.sigma_theta = 0.0;
  const HeldSchedule torque_schedule = ToSchedule(torque, "torque");
  const HeldSchedule payload_schedule = ToSchedule(payload, "payload");
  ArgFinite(ts, "ts");
  if (!(duration > 0.0) || !std::isfinite(duration) || !(ts > 0.0) ||
      std::lround(duration / ts) < 1) {
    throw py::value_error("duration: must be > 0 and at least one sample (ts)");
  }
  const long samples = std::lround(duration / ts);
  const int n = params.num_links();
  std::vector<double> t, theta_cog, load, u;
  std::vector<Eigen::VectorXd> q, qd;
  {
    py::gil_scoped_release release;
    PlantSimulator sim(params, settings, InitialState(params, initial_deg),
                       payload_schedule);
    for (long k = 0; k <= samples; ++k) {
      const PlantSample s = sim.Sample();
      const double uk = sim.Saturate(torque_schedule.At(s.t));
      t.push_back(s.t);
      q.push_back(s.joints.q);
      qd.push_back(s.joints.qd);
      theta_cog.push_back(s.theta_cog);
      load.push_back(s.payload);
      u.push_back(uk);
      if (k == samples || sim.fallen()) break;
      sim.Step(uk);
    }
  }
  const auto column = [&](auto get) {
    py::array_t<double> a(static_cast<py::ssize_t>(t.size()));
    auto v = a.mutable_unchecked<1>();
    for (std::size_t k = 0; k < t.size(); ++k) v(k) = get(k);
    return a;
  };
  py::dict d;
  d["t"] = column([&](std::size_t k) { return t[k]; });
  d["x"] = column([&](std::size_t k) { return q[k](0); });
  for (int i = 0; i < n; ++i) {
    d[py::str("theta" + std::to_string(i))] =
        column([&](std::size_t k) { return q[k](1 + i); });
  }
  d["x_dot"] = column([&](std::size_t k) { return qd[k](0); });
  for (int i = 0; i < n; ++i) {
    d[py::str("theta" + std::to_string(i) + "_dot")] =
        column([&](std::size_t k) { return qd[k](1 + i); });
  }
  d["theta_cog"] = column([&](std::size_t k) { return theta_cog[k]; });
  d["payload"] = column([&](std::size_t k) { return load[k]; });
  d["u"] = column([&](std::size_t k) { return u[k]; });
  return d;
}

}  // namespace

void BindModels(py::module_& m) {
  py::class_<PlantParameters>(m, "PlantParameters",
                              "The robot's physical parameters (docs/plant.md defaults).")
      .def(py::init<>())
      .def_readwrite("base_mass", &PlantParameters::base_mass)
      .def_readwrite("wheel_inertia", &PlantParameters::wheel_inertia)
      .def_readwrite("wheel_radius", &PlantParameters::wheel_radius)
      .def_readwrite("track_width", &PlantParameters::track_width)
      .def_readwrite("gravity", &PlantParameters::gravity)
      .def_readwrite("friction_x", &PlantParameters::friction_x)
      .def_readwrite("friction_theta0", &PlantParameters::friction_theta0)
      .def_readwrite("torque_limit", &PlantParameters::torque_limit)
      .def_readwrite("payload", &PlantParameters::payload)
      .def_readwrite("link_masses", &PlantParameters::link_masses)
      .def_readwrite("link_lengths", &PlantParameters::link_lengths)
      .def_readwrite("servo_kp", &PlantParameters::servo_kp)
      .def_readwrite("servo_kd", &PlantParameters::servo_kd)
      .def_readwrite("arm_setpoint", &PlantParameters::arm_setpoint)
      .def_property_readonly("num_links", &PlantParameters::num_links)
      .def_property_readonly("rho", &PlantParameters::rho)
      .def("validate", &PlantParameters::Validate)
      .def("to_yaml", &PlantParametersYaml)
      .def_static("from_yaml", &ParsePlantParameters, py::arg("yaml_text"),
                  py::arg("source") = "<string>")
      .def_static("load", &LoadPlantParameters, py::arg("path"))
      .def(py::self == py::self);

  m.def("simulate", &Simulate, py::arg("plant") = "full",
        py::arg("params") = PlantParameters(), py::arg("duration") = 1.0,
        py::arg("torque") = py::float_(0.0), py::arg("payload") = py::float_(0.0),
        py::arg("initial_deg") = std::vector<double>(), py::arg("ts") = 0.01,
        py::arg("dt") = 1e-3, py::arg("integrator") = "rk4",
        "One open-loop run of a fidelity (full | rigid | pendulum) under a torque (a "
        "number or [[t, N·m], ...] held) and a payload schedule (kg): the trace CSV's "
        "columns as numpy arrays, noise-free. It stops at the fall.");

  py::class_<PlantSimulator>(m, "PlantSimulator",
                             "The plant advanced one control sample at a time.")
      .def(py::init([](const std::string& plant, const PlantParameters& params,
                       const std::vector<double>& initial_deg, const py::object& payload,
                       double ts, double dt, const std::string& integrator,
                       std::uint64_t noise_seed, double sigma_x, double sigma_theta) {
             SimulatorSettings s;
             s.plant = ParsePlantFidelity(plant);
             s.integrator = ParseIntegratorKind(integrator);
             s.ts = ts;
             s.dt = dt;
             s.noise = {noise_seed, sigma_x, sigma_theta};
             return PlantSimulator(params, s, InitialState(params, initial_deg),
                                   ToSchedule(payload, "payload"));
           }),
           py::arg("plant") = "full", py::arg("params") = PlantParameters(),
           py::arg("initial_deg") = std::vector<double>(),
           py::arg("payload") = py::float_(0.0), py::arg("ts") = 0.01,
           py::arg("dt") = 1e-3, py::arg("integrator") = "rk4", py::arg("noise_seed") = 1,
           py::arg("sigma_x") = 1e-4, py::arg("sigma_theta") = 1e-3)
      .def(
          "step",
          [](PlantSimulator& s, double torque) {
            ArgFinite(torque, "torque");
            py::gil_scoped_release release;
            s.Step(torque);
          },
          py::arg("torque"))
      .def(
          "measure",
          [](PlantSimulator& s) {
            const PlantMeasurement r = s.Measure();
            return py::make_tuple(r.t, r.x, r.theta_cog);
          },
          "(t, x, θ_cog) measured, with the sensor noise.")
      .def("sample", [](const PlantSimulator& s) { return SampleDict(s.Sample()); })
      .def("saturate", &PlantSimulator::Saturate)
      .def_property_readonly("time", &PlantSimulator::time)
      .def_property_readonly("fallen", &PlantSimulator::fallen)
      .def_property_readonly("state", &PlantSimulator::state,
                             py::return_value_policy::reference_internal);

  py::class_<RobotLinearization>(m, "RobotLinearization")
      .def_property_readonly(
          "plant", [](const RobotLinearization& r) { return ToString(r.plant); })
      .def_readonly("payload", &RobotLinearization::payload)
      .def_readonly("rho", &RobotLinearization::rho)
      .def_readonly("x_op", &RobotLinearization::x_op)
      .def_readonly("u_op", &RobotLinearization::u_op)
      .def_readonly("continuous", &RobotLinearization::continuous)
      .def_readonly("discrete", &RobotLinearization::discrete);
  m.def(
      "linearize",
      [](const std::string& plant, const PlantParameters& params, double ts) {
        return LinearizeUpright(ParsePlantFidelity(plant), params, ts);
      },
      py::arg("plant") = "full", py::arg("params") = PlantParameters(),
      py::arg("ts") = 0.01, ReleaseGil(),
      "The local model at upright (continuous and ZOH at ts), by AD.");

  py::class_<RobotLpvGrid>(m, "RobotLpvGrid")
      .def_readonly("points", &RobotLpvGrid::points)
      .def_readonly("continuous", &RobotLpvGrid::continuous)
      .def_readonly("discrete", &RobotLpvGrid::discrete);
  m.def(
      "lpv_grid",
      [](const std::string& plant, const PlantParameters& params,
         const std::vector<double>& rho,
         double ts) { return BuildLpvGrid(ParsePlantFidelity(plant), params, rho, ts); },
      py::arg("plant") = "pendulum", py::arg("params") = PlantParameters(),
      py::arg("rho") = std::vector<double>{0.2, 0.3, 0.4}, py::arg("ts") = 0.01,
      ReleaseGil(), "Local models over ρ = m_last + m_p (kg): the LPV grid.");
  m.def(
      "state_names",
      [](const std::string& plant, const PlantParameters& params) {
        return StateNames(ParsePlantFidelity(plant), params);
      },
      py::arg("plant") = "full", py::arg("params") = PlantParameters());
}

}  // namespace ampc::python
