#include "ampc/identification/tank_greybox.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <ceres/ceres.h>

#include "ampc/core/systems/discretize.h"
#include "ceres_log_internal.h"

namespace ampc {
namespace {

// Simulation error of h1, h2 over the log. Parameter blocks: θ = (a1..a4, γ1, γ2) and
// the initial upper levels (h3, h4).
class TankOutputError {
 public:
  TankOutputError(const LogData& log, Eigen::Vector4d area, Eigen::Vector2d k, double g,
                  int substeps)
      : u_(log.u),
        y_(log.y),
        ts_(log.ts),
        area_(area),
        k_(k),
        g_(g),
        substeps_(substeps) {}

  template <typename T>
  bool operator()(const T* theta, const T* upper, T* residuals) const {
    using std::sqrt;
    const T tiny(1e-9);
    const auto f = [&](const Eigen::Matrix<T, 4, 1>& h, double v1, double v2) {
      Eigen::Matrix<T, 4, 1> q, d;
      for (int i = 0; i < 4; ++i) {
        const T hi = h(i) > tiny ? h(i) : tiny;
        q(i) = theta[i] * sqrt(T(2.0 * g_) * hi);
      }
      d(0) = (q(2) - q(0) + theta[4] * T(k_(0) * v1)) / T(area_(0));
      d(1) = (q(3) - q(1) + theta[5] * T(k_(1) * v2)) / T(area_(1));
      d(2) = ((T(1.0) - theta[5]) * T(k_(1) * v2) - q(2)) / T(area_(2));
      d(3) = ((T(1.0) - theta[4]) * T(k_(0) * v1) - q(3)) / T(area_(3));
      return d;
    };
    Eigen::Matrix<T, 4, 1> h;
    h << T(y_(0, 0)), T(y_(0, 1)), upper[0], upper[1];
    const double dt = ts_ / substeps_;
    const Eigen::Index n = y_.rows();
    for (Eigen::Index t = 0; t < n; ++t) {
      residuals[2 * t] = T(y_(t, 0)) - h(0);
      residuals[2 * t + 1] = T(y_(t, 1)) - h(1);
      const double v1 = u_(t, 0), v2 = u_(t, 1);
      for (int s = 0; s < substeps_; ++s) {
        const Eigen::Matrix<T, 4, 1> k1 = f(h, v1, v2);
        const Eigen::Matrix<T, 4, 1> k2 = f(h + T(dt / 2) * k1, v1, v2);
        const Eigen::Matrix<T, 4, 1> k3 = f(h + T(dt / 2) * k2, v1, v2);
        const Eigen::Matrix<T, 4, 1> k4 = f(h + T(dt) * k3, v1, v2);
        h += T(dt / 6) * (k1 + T(2.0) * k2 + T(2.0) * k3 + k4);
      }
    }
    return true;
  }

 private:
  Eigen::MatrixXd u_, y_;
  double ts_;
  Eigen::Vector4d area_;
  Eigen::Vector2d k_;
  double g_;
  int substeps_;
};

int Index(const Plant& plant, const char* name) {
  const int i = plant.ParameterIndex(name);
  if (i < 0) {
    throw std::invalid_argument(
        std::string("FitQuadrupleTankGreyBox: the plant has no parameter ") + name +
        " (not the quadruple tank)");
  }
  return i;
}

}  // namespace

TankGreyBoxFit FitQuadrupleTankGreyBox(const LogData& log, const Plant& plant,
                                       const Eigen::VectorXd& p, int max_iterations) {
  const char* names[6] = {"a1", "a2", "a3", "a4", "gamma1", "gamma2"};
  int idx[6];
  for (int i = 0; i < 6; ++i) idx[i] = Index(plant, names[i]);
  if (log.u.cols() != 2 || log.y.cols() != 2 || log.samples() < 20) {
    throw std::invalid_argument(
        "FitQuadrupleTankGreyBox: the log needs inputs v1, v2, outputs h1, h2 and at "
        "least 20 samples");
  }
  const Eigen::Vector4d area(p(Index(plant, "A1")), p(Index(plant, "A2")),
                             p(Index(plant, "A3")), p(Index(plant, "A4")));
  const Eigen::Vector2d k(p(Index(plant, "k1")), p(Index(plant, "k2")));
  const double g = p(Index(plant, "gravity"));
  double theta[6];
  for (int i = 0; i < 6; ++i) theta[i] = p(idx[i]);
  // Initial upper levels: their equilibrium for the first voltages and the guess.
  double upper[2];
  for (int j = 0; j < 2; ++j) {
    const double flow = (1.0 - theta[5 - j]) * k(1 - j) * log.u(0, 1 - j);
    upper[j] = std::max(1e-3, flow * flow / (theta[2 + j] * theta[2 + j] * 2.0 * g));
  }
  const int substeps = std::max(1, static_cast<int>(std::ceil(log.ts / 0.25)));
  const int n = log.samples();
  ceres::Problem problem;
  auto* cost = new ceres::AutoDiffCostFunction<TankOutputError, ceres::DYNAMIC, 6, 2>(
      new TankOutputError(log, area, k, g, substeps), 2 * n);
  problem.AddResidualBlock(cost, nullptr, theta, upper);
  for (int i = 0; i < 4; ++i) problem.SetParameterLowerBound(theta, i, 1e-6);
  for (int i = 4; i < 6; ++i) {
    problem.SetParameterLowerBound(theta, i, 1e-6);
    problem.SetParameterUpperBound(theta, i, 1.0 - 1e-6);
  }
  for (int j = 0; j < 2; ++j) problem.SetParameterLowerBound(upper, j, 1e-6);
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = max_iterations;
  options.function_tolerance = 1e-12;
  options.parameter_tolerance = 1e-12;
  options.logging_type = ceres::SILENT;
  options.num_threads = 1;
  ceres::Solver::Summary summary;
  identification_internal::QuietCeresLog();
  ceres::Solve(options, &problem, &summary);

  TankGreyBoxFit fit;
  fit.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  fit.termination = ceres::TerminationTypeToString(summary.termination_type);
  // Residuals and fit figures at the solution.
  std::vector<double> r(static_cast<std::size_t>(2 * n));
  {
    const double* blocks[2] = {theta, upper};
    cost->Evaluate(blocks, r.data(), nullptr);
  }
  for (int o = 0; o < 2; ++o) {
    double e2 = 0, d2 = 0;
    const double mean = log.y.col(o).mean();
    for (int t = 0; t < n; ++t) {
      e2 +=
          r[static_cast<std::size_t>(2 * t + o)] * r[static_cast<std::size_t>(2 * t + o)];
      d2 += (log.y(t, o) - mean) * (log.y(t, o) - mean);
    }
    fit.residual_rms(o) = std::sqrt(e2 / n);
    fit.fit_percent(o) = d2 > 0 ? 100.0 * (1.0 - std::sqrt(e2 / d2)) : 0.0;
  }
  Eigen::VectorXd std_dev = Eigen::VectorXd::Constant(6, std::nan(""));
  ceres::Covariance::Options copt;
  copt.algorithm_type = ceres::DENSE_SVD;
  ceres::Covariance covariance(copt);
  std::vector<std::pair<const double*, const double*>> pairs = {{theta, theta}};
  if (summary.IsSolutionUsable() && covariance.Compute(pairs, &problem)) {
    Eigen::Matrix<double, 6, 6, Eigen::RowMajor> c;
    covariance.GetCovarianceBlock(theta, theta, c.data());
    const double sigma2 = 2.0 * summary.final_cost / std::max(1, 2 * n - 8);
    std_dev = (sigma2 * c.diagonal().array()).max(0.0).sqrt();
    fit.covariance_available = true;
  }
  fit.p = p;
  for (int i = 0; i < 6; ++i) {
    fit.p(idx[i]) = theta[i];
    const PlantParameterSpec& spec = plant.parameters()[static_cast<std::size_t>(idx[i])];
    fit.quantities.push_back({names[i], spec.unit, theta[i], std_dev(i),
                              theta[i] - 1.96 * std_dev(i),
                              theta[i] + 1.96 * std_dev(i)});
  }

  // The linearization at the equilibrium of the mean voltages.
  Eigen::VectorXd pe = fit.p;
  pe(Index(plant, "v1_op")) = log.u.col(0).mean();
  pe(Index(plant, "v2_op")) = log.u.col(1).mean();
  const auto [x0, u0] = plant.Equilibrium(pe);
  const Linearization lin = plant.Linearize(x0, u0, pe);
  StateSpace cont{lin.A, lin.B, plant.OutputJacobian(x0, pe),
                  Eigen::MatrixXd::Zero(plant.ny(), plant.nu()), 0.0};
  LpvFile& file = fit.file;
  file.parameter = log.schedule_name;
  file.ts = log.ts;
  file.source = "ampc identify --model greybox --plant " + plant.name() +
                ": a1..a4, gamma1, gamma2 by output error on the nonlinear equations "
                "(Johansson 2000), the linearization at the equilibrium of the mean "
                "voltages, from " +
                log.file;
  for (const SignalSpec& s : plant.states()) file.states.push_back(s.name);
  file.inputs = log.input_names;
  file.outputs = log.output_names;
  LpvFilePoint point;
  point.rho = log.rho(0);
  point.continuous = cont;
  point.discrete = DiscretizeZoh(cont, log.ts);
  point.x_op = x0;
  point.u_op = u0;
  for (const EstimatedQuantity& q : fit.quantities) point.fit[q.name] = q.value;
  for (int o = 0; o < 2; ++o) {
    point.fit[log.output_names[static_cast<std::size_t>(o)] + ".fit_percent"] =
        fit.fit_percent(o);
  }
  point.fit["samples"] = n;
  file.points.push_back(std::move(point));
  return fit;
}

}  // namespace ampc
