#include "ampc/solvers/nlp/nlp_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <coin/IpIpoptApplication.hpp>
#include <coin/IpTNLP.hpp>

#include "ampc/solvers/nlp/ipopt_internal.h"

namespace ampc {

void NlpSettings::Validate() const {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("NlpSettings: " + what);
  };
  if (!(tolerance > 0.0) || !std::isfinite(tolerance)) fail("tolerance must be > 0");
  if (!(constraint_tolerance > 0.0) || !std::isfinite(constraint_tolerance)) {
    fail("constraint_tolerance must be > 0");
  }
  if (max_iterations < 1) fail("max_iterations must be >= 1");
  if (!(warm_start_mu_init > 0.0) || !std::isfinite(warm_start_mu_init)) {
    fail("warm_start_mu_init must be > 0");
  }
  if (!(time_limit_s > 0.0)) fail("time_limit_s must be > 0");
}

std::string ValidateNlpProblem(const NlpProblem& problem) {
  std::ostringstream s;
  const int n = problem.num_variables();
  const int m = problem.num_constraints();
  if (n < 1 || m < 0) {
    s << "sizes n = " << n << ", m = " << m << " (need n >= 1, m >= 0)";
    return s.str();
  }
  Eigen::VectorXd xl(n), xu(n), gl(m), gu(m);
  problem.Bounds(xl, xu, gl, gu);
  for (int i = 0; i < n; ++i) {
    if (std::isnan(xl(i)) || std::isnan(xu(i)) || xl(i) > xu(i)) {
      s << "variable bounds at " << i << " are NaN or x_l > x_u (" << xl(i) << " > "
        << xu(i) << ")";
      return s.str();
    }
  }
  for (int i = 0; i < m; ++i) {
    if (std::isnan(gl(i)) || std::isnan(gu(i)) || gl(i) > gu(i)) {
      s << "constraint bounds at " << i << " are NaN or g_l > g_u (" << gl(i) << " > "
        << gu(i) << ")";
      return s.str();
    }
  }
  const Eigen::VectorXd x0 = problem.InitialGuess();
  if (x0.size() != n) {
    s << "initial guess has size " << x0.size() << ", expected " << n;
    return s.str();
  }
  if (!x0.allFinite()) return "initial guess has a NaN or infinite entry";
  const NlpSparsity jac = problem.JacobianStructure();
  if (jac.rows.size() != jac.cols.size()) {
    return "Jacobian structure: rows and cols differ in length";
  }
  for (int k = 0; k < jac.nonzeros(); ++k) {
    if (jac.rows[k] < 0 || jac.rows[k] >= m || jac.cols[k] < 0 || jac.cols[k] >= n) {
      s << "Jacobian entry " << k << " at (" << jac.rows[k] << ", " << jac.cols[k]
        << ") is outside the " << m << "×" << n << " matrix";
      return s.str();
    }
  }
  if (problem.HasHessian()) {
    const NlpSparsity hes = problem.HessianStructure();
    if (hes.rows.size() != hes.cols.size()) {
      return "Hessian structure: rows and cols differ in length";
    }
    for (int k = 0; k < hes.nonzeros(); ++k) {
      if (hes.rows[k] < 0 || hes.rows[k] >= n || hes.cols[k] < 0 || hes.cols[k] >= n) {
        s << "Hessian entry " << k << " at (" << hes.rows[k] << ", " << hes.cols[k]
          << ") is outside the " << n << "×" << n << " matrix";
        return s.str();
      }
      if (hes.rows[k] < hes.cols[k]) {
        s << "Hessian entry " << k << " at (" << hes.rows[k] << ", " << hes.cols[k]
          << ") is in the upper triangle (give the lower one)";
        return s.str();
      }
    }
  }
  return {};
}

NlpResult NlpSolver::Solve(const NlpProblem& problem, const NlpSettings& settings) {
  return Run(problem, settings, nullptr);
}

NlpResult NlpSolver::Solve(const NlpProblem& problem, const NlpSettings& settings,
                           const NlpWarmStart& warm) {
  return Run(problem, settings, &warm);
}

NlpResult NlpSolver::Run(const NlpProblem& problem, const NlpSettings& settings,
                         const NlpWarmStart* warm) {
  settings.Validate();
  NlpResult result;
  if (std::string why = ValidateNlpProblem(problem); !why.empty()) {
    result.status = QpStatus::kInvalidInput;
    result.message = std::move(why);
    return result;
  }
  if (warm != nullptr) {
    const Eigen::Index n = problem.num_variables(), m = problem.num_constraints();
    const auto check = [&result](const Eigen::VectorXd& v, Eigen::Index size,
                                 const char* name) {
      if (v.size() != size) {
        result.message = std::string("warm start: ") + name + " has size " +
                         std::to_string(v.size()) + ", expected " + std::to_string(size);
      } else if (!v.allFinite()) {
        result.message = std::string("warm start: ") + name + " has a NaN or Inf entry";
      }
      return result.message.empty();
    };
    if (!check(warm->x, n, "x") || !check(warm->lambda, m, "lambda") ||
        !check(warm->z, n, "z")) {
      result.status = QpStatus::kInvalidInput;
      return result;
    }
  }
  const auto start = std::chrono::steady_clock::now();
  DoSolve(problem, settings, warm, &result);
  result.solve_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

namespace {

using Ipopt::Index;
using Ipopt::Number;

// Adapts an NlpProblem to Ipopt's TNLP.
class NlpTnlp : public Ipopt::TNLP {
 public:
  NlpTnlp(const NlpProblem& problem, bool use_hessian, double time_limit_s,
          const NlpWarmStart* warm, NlpResult* result)
      : p_(problem),
        warm_(warm),
        use_hessian_(use_hessian),
        time_limit_s_(time_limit_s),
        start_(std::chrono::steady_clock::now()),
        result_(result),
        jacobian_(problem.JacobianStructure()),
        hessian_(use_hessian ? problem.HessianStructure() : NlpSparsity{}) {}

  bool time_up() const { return time_up_; }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = p_.num_variables();
    m = p_.num_constraints();
    nnz_jac_g = jacobian_.nonzeros();
    nnz_h_lag = hessian_.nonzeros();
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    Eigen::Map<Eigen::VectorXd> xl(x_l, n), xu(x_u, n), gl(g_l, m), gu(g_u, m);
    p_.Bounds(xl, xu, gl, gu);
    for (Index i = 0; i < n; ++i) {
      xl(i) = internal::ToIpoptBound(xl(i));
      xu(i) = internal::ToIpoptBound(xu(i));
    }
    for (Index i = 0; i < m; ++i) {
      gl(i) = internal::ToIpoptBound(gl(i));
      gu(i) = internal::ToIpoptBound(gu(i));
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_L,
                          Number* z_U, Index m, bool init_lambda,
                          Number* lambda) override {
    if (warm_ != nullptr) {
      // z = z_U − z_L: each sign goes to its own bound's multiplier.
      if (init_x) Eigen::Map<Eigen::VectorXd>(x, n) = warm_->x;
      if (init_z) {
        Eigen::Map<Eigen::VectorXd>(z_L, n) = (-warm_->z).cwiseMax(0.0);
        Eigen::Map<Eigen::VectorXd>(z_U, n) = warm_->z.cwiseMax(0.0);
      }
      if (init_lambda && m > 0) Eigen::Map<Eigen::VectorXd>(lambda, m) = warm_->lambda;
      return true;
    }
    if (init_x) Eigen::Map<Eigen::VectorXd>(x, n) = p_.InitialGuess();
    if (init_z) {
      std::fill(z_L, z_L + n, 0.0);
      std::fill(z_U, z_U + n, 0.0);
    }
    if (init_lambda) std::fill(lambda, lambda + m, 0.0);
    return true;
  }

  bool eval_f(Index n, const Number* x, bool /*new_x*/, Number& obj_value) override {
    obj_value = p_.Objective(Eigen::Map<const Eigen::VectorXd>(x, n));
    return std::isfinite(obj_value);
  }

  bool eval_grad_f(Index n, const Number* x, bool /*new_x*/, Number* grad_f) override {
    p_.Gradient(Eigen::Map<const Eigen::VectorXd>(x, n),
                Eigen::Map<Eigen::VectorXd>(grad_f, n));
    return true;
  }

  bool eval_g(Index n, const Number* x, bool /*new_x*/, Index m, Number* g) override {
    if (m > 0) {
      p_.Constraints(Eigen::Map<const Eigen::VectorXd>(x, n),
                     Eigen::Map<Eigen::VectorXd>(g, m));
    }
    return true;
  }

  bool eval_jac_g(Index n, const Number* x, bool /*new_x*/, Index /*m*/, Index nele_jac,
                  Index* iRow, Index* jCol, Number* values) override {
    if (values == nullptr) {
      std::copy(jacobian_.rows.begin(), jacobian_.rows.end(), iRow);
      std::copy(jacobian_.cols.begin(), jacobian_.cols.end(), jCol);
    } else if (nele_jac > 0) {
      p_.JacobianValues(Eigen::Map<const Eigen::VectorXd>(x, n),
                        Eigen::Map<Eigen::VectorXd>(values, nele_jac));
    }
    return true;
  }

  bool eval_h(Index n, const Number* x, bool /*new_x*/, Number obj_factor, Index m,
              const Number* lambda, bool /*new_lambda*/, Index nele_hess, Index* iRow,
              Index* jCol, Number* values) override {
    if (!use_hessian_) return false;
    if (values == nullptr) {
      std::copy(hessian_.rows.begin(), hessian_.rows.end(), iRow);
      std::copy(hessian_.cols.begin(), hessian_.cols.end(), jCol);
    } else if (nele_hess > 0) {
      p_.HessianValues(Eigen::Map<const Eigen::VectorXd>(x, n), obj_factor,
                       Eigen::Map<const Eigen::VectorXd>(lambda, m),
                       Eigen::Map<Eigen::VectorXd>(values, nele_hess));
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn /*status*/, Index n, const Number* x,
                         const Number* z_L, const Number* z_U, Index m, const Number* g,
                         const Number* lambda, Number obj_value,
                         const Ipopt::IpoptData* /*ip_data*/,
                         Ipopt::IpoptCalculatedQuantities* /*ip_cq*/) override {
    result_->x = Eigen::Map<const Eigen::VectorXd>(x, n);
    result_->lambda = Eigen::Map<const Eigen::VectorXd>(lambda, m);
    result_->z = Eigen::Map<const Eigen::VectorXd>(z_U, n) -
                 Eigen::Map<const Eigen::VectorXd>(z_L, n);
    result_->objective = obj_value;
    // Violation of the original bounds (Ipopt may relax them slightly).
    Eigen::VectorXd xl(n), xu(n), gl(m), gu(m);
    p_.Bounds(xl, xu, gl, gu);
    double violation = 0.0;
    for (Index i = 0; i < n; ++i) {
      if (xl(i) > -kQpInfinity) violation = std::max(violation, xl(i) - x[i]);
      if (xu(i) < kQpInfinity) violation = std::max(violation, x[i] - xu(i));
    }
    for (Index i = 0; i < m; ++i) {
      if (gl(i) > -kQpInfinity) violation = std::max(violation, gl(i) - g[i]);
      if (gu(i) < kQpInfinity) violation = std::max(violation, g[i] - gu(i));
    }
    result_->constraint_violation = violation;
  }

  bool intermediate_callback(Ipopt::AlgorithmMode /*mode*/, Index iter,
                             Number /*obj_value*/, Number /*inf_pr*/, Number /*inf_du*/,
                             Number /*mu*/, Number /*d_norm*/,
                             Number /*regularization_size*/, Number /*alpha_du*/,
                             Number /*alpha_pr*/, Index /*ls_trials*/,
                             const Ipopt::IpoptData* /*ip_data*/,
                             Ipopt::IpoptCalculatedQuantities* /*ip_cq*/) override {
    result_->iterations = iter;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    if (elapsed > time_limit_s_) {
      time_up_ = true;
      return false;
    }
    return true;
  }

 private:
  const NlpProblem& p_;
  const NlpWarmStart* warm_;
  bool use_hessian_;
  double time_limit_s_;
  std::chrono::steady_clock::time_point start_;
  NlpResult* result_;
  NlpSparsity jacobian_;
  NlpSparsity hessian_;
  bool time_up_ = false;
};

class IpoptNlpSolver final : public NlpSolver {
 public:
  std::string_view id() const override { return "ipopt"; }

 protected:
  void DoSolve(const NlpProblem& problem, const NlpSettings& settings,
               const NlpWarmStart* warm, NlpResult* result) override {
    const int print_level = settings.verbose ? 5 : 0;
    if (Ipopt::IsNull(app_) || print_level != print_level_) {
      std::string error;
      app_ = internal::MakeIpoptApplication(print_level, &error);
      print_level_ = print_level;
      if (Ipopt::IsNull(app_)) {
        result->status = QpStatus::kNumericalError;
        result->message = error;
        return;
      }
    }
    Ipopt::SmartPtr<Ipopt::IpoptApplication>& app = app_;
    const bool exact = problem.HasHessian() && !settings.quasi_newton;
    Ipopt::OptionsList& o = *app->Options();
    o.SetNumericValue("tol", settings.tolerance);
    o.SetNumericValue("constr_viol_tol", settings.constraint_tolerance);
    o.SetIntegerValue("max_iter", settings.max_iterations);
    o.SetNumericValue("bound_relax_factor", 0.0);  // Feasible w.r.t. the given bounds.
    // The application persists: every option is set at every solve.
    o.SetNumericValue("max_cpu_time",
                      std::isfinite(settings.time_limit_s) ? settings.time_limit_s : 1e6);
    o.SetStringValue("hessian_approximation", exact ? "exact" : "limited-memory");
    internal::SetIpoptStartOptions(&o, warm != nullptr, settings.warm_start_mu_init);
    Ipopt::SmartPtr<NlpTnlp> tnlp =
        new NlpTnlp(problem, exact, settings.time_limit_s, warm, result);
    const Ipopt::ApplicationReturnStatus status =
        app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(Ipopt::GetRawPtr(tnlp)));
    result->status = internal::StatusFromIpopt(status, tnlp->time_up(), &result->message);
  }

 private:
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app_;  // made once, reused by every solve
  int print_level_ = -1;
};

}  // namespace

std::unique_ptr<NlpSolver> MakeIpoptNlpSolver() {
  return std::make_unique<IpoptNlpSolver>();
}

}  // namespace ampc
