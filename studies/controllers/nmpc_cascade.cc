#include "ampc/studies/controllers/nmpc_cascade.h"

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "ampc/common/input_error.h"
#include "ampc/common/limits.h"
#include "ampc/models/cog.h"
#include "ampc/models/robot_models.h"
#include "ampc/studies/controllers/builtin_controllers_internal.h"
#include "ampc/studies/controllers/cascade_design.h"

namespace ampc {

namespace {

NmpcSettings WithPendulumBounds(NmpcSettings s, double limit) {
  s.u_min = Eigen::VectorXd::Constant(1, -limit);
  s.u_max = Eigen::VectorXd::Constant(1, limit);
  s.soft_state = 1;  // θ
  return s;
}

}  // namespace

NmpcCascade::NmpcCascade(const NmpcCascadeSettings& settings)
    : settings_(settings),
      sample_dynamics_(std::make_shared<PendulumDynamics>(PendulumRhs{}, settings.ts,
                                                          settings.substeps)),
      nmpc_(std::make_unique<NonlinearMpc>(
          std::make_shared<PendulumDynamics>(PendulumRhs{}, settings.interval,
                                             settings.substeps),
          WithPendulumBounds(settings.nmpc, settings.torque_limit), settings.ts)),
      ekf_(sample_dynamics_, settings.ekf),
      outer_(settings.outer_model, settings.ts, settings.outer) {
  settings_.plant.Validate();
}

Eigen::VectorXd NmpcCascade::PendulumParametersAt(double rho) const {
  PlantParameters p = settings_.plant;
  p.payload = p.PayloadFor(rho);
  const CenterOfGravity<double> cog = LockedArmCenterOfGravity(p);
  Eigen::VectorXd v(PendulumRhs::kNumParameters);
  v << p.effective_base_mass(), cog.mass, cog.length, p.wheel_radius, p.gravity, 0.0, 0.0,
      0.0, 0.0;
  if (settings_.rigid) {
    const RigidBody body = LockedArmBody(p);
    v(6) = body.inertia_cog;
    v(7) = p.friction_x;
    v(8) = p.friction_theta0;
  }
  return v;
}

CascadeOutput NmpcCascade::Step(const CascadeMeasurement& m) {
  CascadeOutput out;
  out.theta_ref = outer_.Step(m.x_ref, m.x);
  if (!cached_rho_ || *cached_rho_ != m.rho) {
    cached_p_ = PendulumParametersAt(m.rho);
    cached_rho_ = m.rho;
  }
  if (!started_) {
    Eigen::VectorXd s0 = Eigen::VectorXd::Zero(4);
    s0(0) = m.x;
    s0(1) = m.theta;
    ekf_.Initialize(s0);
    started_ = true;
  }
  ekf_.Update(Eigen::Vector2d(m.x, m.theta));
  const Eigen::VectorXd s = ekf_.state();
  p_ = cached_p_;
  p_(5) = ekf_.disturbance()(0);
  s_ref_.setZero(4);
  s_ref_(0) = s(0);  // x is not weighted (the outer loop's job)
  s_ref_(1) = out.theta_ref;
  s_ref_(2) = s(2);
  u_.setConstant(1, last_torque_);
  const NmpcStepReport& r = nmpc_->Step(s, s_ref_, u_, p_);
  out.torque = std::clamp(r.u(0), -settings_.torque_limit, settings_.torque_limit);
  last_torque_ = out.torque;
  u_.setConstant(1, out.torque);
  ekf_.Predict(u_, cached_p_);
  out.has_qp = true;
  out.qp_status = r.status;
  out.qp_iterations = r.iterations;
  out.qp_time_us = r.solve_time_s * 1e6;
  out.cost = r.cost;
  out.slack = r.slack;
  out.fallback = r.fallback != MpcFallback::kNone;
  return out;
}

void NmpcCascade::Reset() {
  nmpc_->Reset();
  outer_.Reset();
  started_ = false;
  last_torque_ = 0.0;
}

namespace {

ControllerDefinition NmpcRow() {
  ControllerDefinition d;
  auto& f = d.settings;
  f.push_back(TextSetting("model", "pendulum", {"pendulum", "rigid"},
                          "prediction and EKF model at the measured ρ: the virtual "
                          "inverted pendulum, or the rigid model (the locked arm's "
                          "inertia about its centre of gravity and the frictions)"));
  f.push_back(
      IntegerSetting("horizon", 20, "N, shooting intervals (N·h = 0.8 s by default)")
          .AtLeast(1)
          .AtMost(kMaxHorizon)
          .Search(5, 60));
  f.push_back(NumberSetting("interval", 0.04, "shooting interval h, s").Positive());
  f.push_back(IntegerSetting("substeps", 1, "RK4 steps per interval")
                  .AtLeast(1)
                  .AtMost(kMaxSubsteps));
  f.push_back(SearchDecades(
      NumberSetting("theta_weight", 200.0, "Q on θ − θ_ref per interval (rad)")
          .NonNegative(),
      3));
  f.push_back(
      SearchDecades(NumberSetting("theta_rate_weight", 1.0, "Q on θ̇ per interval (rad/s)")
                        .NonNegative(),
                    3));
  f.push_back(SearchDecades(
      NumberSetting("x_rate_weight", 0.0, "Q on ẋ − ẋ̂₀ per interval (m/s)").NonNegative(),
      1));
  f.push_back(NumberSetting("terminal_factor", 10.0,
                            "Q_N = terminal_factor · Q (the last node's weight)")
                  .NonNegative());
  f.push_back(SearchDecades(
      NumberSetting("input_weight", 0.0, "R on τ per interval (N·m)").NonNegative(), 1));
  f.push_back(SearchDecades(
      NumberSetting("input_rate_weight", 0.1, "R_Δ on Δτ per interval (N·m)")
          .NonNegative(),
      3));
  f.push_back(
      NumberSetting("theta_bound", 0.5, "soft bound |θ| ≤ theta_bound, rad").Positive());
  f.push_back(SearchDecades(
      NumberSetting("slack_weight", 1e5, "ρ_ε, quadratic weight of the θ slack")
          .Positive(),
      3));
  f.push_back(TextSetting("solver", "ipopt", {"ipopt", "rti"},
                          "ipopt: the NLP solved to convergence every sample; rti: one "
                          "Gauss–Newton SQP step per sample on a QP backend"));
  std::vector<std::string> backends;
  for (const QpSolverInfo& info : ListQpSolvers()) {
    if (info.available) backends.push_back(info.id);
  }
  f.push_back(TextSetting("rti_backend", "active_set", backends,
                          "QP backend of the real-time iteration (ampc solvers)"));
  f.push_back(
      TextSetting("rti_qp", "stagewise", {"stagewise", "sparse"},
                  "QP of the real-time iteration: stagewise (set up once, values "
                  "only after; ipm's Riccati engine can take it) or sparse (built "
                  "from the NLP's Jacobian every sample)"));
  f.push_back(
      TextSetting("rti_ipm_engine", "auto", {"auto", "kkt", "normal", "dense", "riccati"},
                  "engine of rti_backend ipm (auto: Riccati on the stagewise QP)"));
  f.push_back(
      NumberSetting("rti_tolerance", 1e-6, "absolute tolerance (eps_abs) of the RTI's QP")
          .Positive());
  f.push_back(NumberSetting("tolerance", 1e-6, "Ipopt tolerance (tol)").Positive());
  f.push_back(IntegerSetting("max_iterations", 100, "Ipopt iterations per sample")
                  .AtLeast(1)
                  .AtMost(kMaxSolverIterations));
  f.push_back(NumberSetting("warm_mu_init", 1e-6,
                            "Ipopt's initial barrier parameter (mu_init) of the "
                            "warm-started solves (every sample but the first)")
                  .Positive());
  f.push_back(NumberSetting("time_limit", 1.0,
                            "wall-time limit per solve, s (then the fallback: shifted "
                            "plan, then hold); results depend on the machine when it "
                            "binds")
                  .Positive());
  f.push_back(SearchDecades(NumberSetting("ekf.state_noise", 1e-8,
                                          "EKF: variance of the noise on each state per "
                                          "sample")
                                .Positive(),
                            3));
  f.push_back(SearchDecades(
      NumberSetting(
          "ekf.disturbance_noise", 1e-2,
          "EKF: variance of the input-disturbance increments per sample, (N·m)²")
          .Positive(),
      3));
  f.push_back(
      NumberSetting("ekf.sigma_x", 1e-4, "EKF: standard deviation of x, m").Positive());
  f.push_back(NumberSetting("ekf.sigma_theta", 1e-3, "EKF: standard deviation of θ, rad")
                  .Positive());
  AddLqgLoopFields("outer", DefaultLqgPositionLoop(), &f);
  f.push_back(NumberSetting("theta_ref_limit", 0.35, "|θ_ref| bound, rad").Positive());
  d.build = [](const ControllerSettings& s, const ControllerContext& c) {
    const DesignModels design = MakeDesignModels(c.plant);
    NmpcCascadeSettings m;
    m.plant = c.plant;
    m.rigid = s.Text("model") == "rigid";
    m.interval = s.Number("interval");
    m.substeps = s.Integer("substeps");
    NmpcSettings& n = m.nmpc;
    n.horizon = s.Integer("horizon");
    n.state_weight =
        Eigen::Vector4d(0.0, s.Number("theta_weight"), s.Number("x_rate_weight"),
                        s.Number("theta_rate_weight"));
    n.terminal_weight = s.Number("terminal_factor") * n.state_weight;
    n.input_weight = Eigen::VectorXd::Constant(1, s.Number("input_weight"));
    n.input_rate_weight = Eigen::VectorXd::Constant(1, s.Number("input_rate_weight"));
    n.soft_lower = -s.Number("theta_bound");
    n.soft_upper = s.Number("theta_bound");
    n.slack_weight = s.Number("slack_weight");
    n.mode = s.Text("solver") == "rti" ? NmpcMode::kRealTimeIteration : NmpcMode::kIpopt;
    n.qp_backend = s.Text("rti_backend");
    n.rti_qp = s.Text("rti_qp") == "sparse" ? NmpcRtiQp::kSparse : NmpcRtiQp::kStagewise;
    n.qp.ipm.engine = ParseIpmEngine(s.Text("rti_ipm_engine"));
    n.qp.eps_abs = s.Number("rti_tolerance");
    if (n.mode == NmpcMode::kRealTimeIteration && n.qp_backend == "ipm" &&
        n.rti_qp == NmpcRtiQp::kSparse && n.qp.ipm.engine == IpmEngine::kRiccati) {
      throw InputError("", "nmpc_lqg.rti_ipm_engine",
                       "riccati needs rti_qp: stagewise (the sparse QP has no stages)");
    }
    n.qp.time_limit_s = s.Number("time_limit");
    n.nlp.tolerance = s.Number("tolerance");
    n.nlp.constraint_tolerance = s.Number("tolerance");
    n.nlp.max_iterations = s.Integer("max_iterations");
    n.nlp.time_limit_s = s.Number("time_limit");
    n.nlp.warm_start_mu_init = s.Number("warm_mu_init");
    EkfSettings& e = m.ekf;
    e.C = Eigen::MatrixXd::Zero(2, 4);
    e.C(0, 0) = 1.0;
    e.C(1, 1) = 1.0;
    e.state_noise = Eigen::VectorXd::Constant(4, s.Number("ekf.state_noise"));
    e.disturbance_noise = Eigen::VectorXd::Constant(1, s.Number("ekf.disturbance_noise"));
    const double sx = s.Number("ekf.sigma_x"), st = s.Number("ekf.sigma_theta");
    e.measurement_noise = Eigen::Vector2d(sx * sx, st * st);
    e.initial_variance = Eigen::VectorXd::Constant(5, 1.0);
    e.initial_variance(0) = sx * sx;
    e.initial_variance(1) = st * st;
    m.outer_model = design.outer;
    m.outer = LqgLoopFrom(s, "outer", s.Number("theta_ref_limit"));
    m.torque_limit = c.torque_limit;
    m.ts = c.ts;
    return std::unique_ptr<CascadeController>(std::make_unique<NmpcCascade>(m));
  };
  return d;
}

}  // namespace

// The row of nmpc_lqg: the nonlinear MPC on the pendulum at the measured ρ, EKF, LQG
// position loop.
ControllerDefinition NmpcLqgController() {
  ControllerDefinition d = NmpcRow();
  d.name = "nmpc_lqg";
  d.label = "NMPC/LQG";
  d.description =
      "nonlinear MPC (multiple shooting, Ipopt or real-time iteration) on the pendulum "
      "at the measured ρ, EKF, LQG position loop";
  return d;
}

}  // namespace ampc
