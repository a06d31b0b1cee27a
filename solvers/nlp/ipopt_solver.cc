#include "ampc/solvers/nlp/ipopt_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <coin/IpIpoptApplication.hpp>
#include <coin/IpTNLP.hpp>

#include "ampc/solvers/nlp/ipopt_internal.h"

namespace ampc {

namespace internal {

Ipopt::SmartPtr<Ipopt::IpoptApplication> MakeIpoptApplication(int print_level,
                                                              std::string* error) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  // Both must be set before Initialize: "sb" suppresses the banner.
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetIntegerValue("print_level", print_level);
  app->Options()->SetNumericValue("nlp_lower_bound_inf", -kIpoptInfinity);
  app->Options()->SetNumericValue("nlp_upper_bound_inf", kIpoptInfinity);
  // An empty file name: no ipopt.opt is read from the working directory.
  const Ipopt::ApplicationReturnStatus status = app->Initialize(std::string());
  if (status != Ipopt::Solve_Succeeded) {
    if (error != nullptr)
      *error = "Ipopt failed to initialise (code " +
               std::to_string(static_cast<int>(status)) + ")";
    return nullptr;
  }
  return app;
}

void SetIpoptStartOptions(Ipopt::OptionsList* options, bool warm, double warm_mu_init) {
  Ipopt::OptionsList& o = *options;
  if (warm) {
    o.SetStringValue("warm_start_init_point", "yes");
    o.SetNumericValue("warm_start_bound_push", 1e-6);
    o.SetNumericValue("warm_start_bound_frac", 1e-6);
    o.SetNumericValue("warm_start_slack_bound_push", 1e-6);
    o.SetNumericValue("warm_start_slack_bound_frac", 1e-6);
    o.SetNumericValue("warm_start_mult_bound_push", 1e-6);
    o.SetNumericValue("mu_init", warm_mu_init);
  } else {
    // Every option a warm start sets that a cold one reads goes back to Ipopt's default.
    o.SetStringValue("warm_start_init_point", "no");
    o.SetNumericValue("mu_init", 0.1);
  }
}

QpStatus StatusFromIpopt(Ipopt::ApplicationReturnStatus status, bool time_up,
                         std::string* message) {
  const auto say = [message](const char* text) {
    if (message != nullptr) *message = text;
  };
  switch (status) {
    case Ipopt::Solve_Succeeded:
      say("");
      return QpStatus::kSolved;
    case Ipopt::Solved_To_Acceptable_Level:
      say("Ipopt: solved to acceptable level");
      return QpStatus::kSolvedInaccurate;
    case Ipopt::Feasible_Point_Found:
      say("Ipopt: feasible point found (square problem)");
      return QpStatus::kSolvedInaccurate;
    case Ipopt::Infeasible_Problem_Detected:
      say("Ipopt: converged to a point of local infeasibility");
      return QpStatus::kPrimalInfeasible;
    case Ipopt::Diverging_Iterates:
      say("Ipopt: iterates diverging");
      return QpStatus::kDualInfeasible;
    case Ipopt::Maximum_Iterations_Exceeded:
      say("Ipopt: maximum number of iterations exceeded");
      return QpStatus::kMaxIterations;
    case Ipopt::Maximum_CpuTime_Exceeded:
      say("Ipopt: maximum CPU time exceeded");
      return QpStatus::kTimeLimit;
    case Ipopt::User_Requested_Stop:
      if (time_up) {
        say("Ipopt: wall-time limit reached");
        return QpStatus::kTimeLimit;
      }
      say("Ipopt: user requested stop");
      return QpStatus::kNumericalError;
    case Ipopt::Search_Direction_Becomes_Too_Small:
      say("Ipopt: search direction becomes too small");
      return QpStatus::kNumericalError;
    case Ipopt::Restoration_Failed:
      say("Ipopt: restoration phase failed");
      return QpStatus::kNumericalError;
    case Ipopt::Error_In_Step_Computation:
      say("Ipopt: error in step computation");
      return QpStatus::kNumericalError;
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      say("Ipopt: not enough degrees of freedom (more equalities than variables)");
      return QpStatus::kNumericalError;
    case Ipopt::Invalid_Problem_Definition:
      say("Ipopt: invalid problem definition");
      return QpStatus::kNumericalError;
    case Ipopt::Invalid_Option:
      say("Ipopt: invalid option");
      return QpStatus::kNumericalError;
    case Ipopt::Invalid_Number_Detected:
      say("Ipopt: invalid number (NaN/Inf) in a function evaluation");
      return QpStatus::kNumericalError;
    case Ipopt::Insufficient_Memory:
      say("Ipopt: insufficient memory");
      return QpStatus::kNumericalError;
    default:
      say("Ipopt: internal error or exception");
      return QpStatus::kNumericalError;
  }
}

}  // namespace internal

namespace {

using Ipopt::Index;
using Ipopt::Number;

// Nonzeros of a CSC matrix as (row, col, value index) triplets, optionally the lower
// triangle only.
struct Pattern {
  std::vector<Index> rows;
  std::vector<Index> cols;
  std::vector<int> value_index;  // Into the CSC value array.
};

Pattern PatternOf(const SparseMatrixd& m, bool lower_only) {
  Pattern p;
  for (int j = 0; j < m.outerSize(); ++j) {
    for (int k = m.outerIndexPtr()[j]; k < m.outerIndexPtr()[j + 1]; ++k) {
      const int i = m.innerIndexPtr()[k];
      if (lower_only && i < j) continue;
      p.rows.push_back(i);
      p.cols.push_back(j);
      p.value_index.push_back(k);
    }
  }
  return p;
}

// The QP as an Ipopt TNLP: f = ½xᵀPx + qᵀx + r, g = Ax, free variables.
class QpTnlp : public Ipopt::TNLP {
 public:
  // Everything the TNLP reads between calls; owned by IpoptQpSolver.
  struct Data {
    const QpProblem* problem = nullptr;
    SparseMatrixd P;  // Sparse copies of the problem's matrices.
    SparseMatrixd A;
    Pattern hessian;     // Lower triangle of P.
    Pattern jacobian;    // All of A.
    Eigen::VectorXd x0;  // Starting point (n); zeros for a cold start.
    Eigen::VectorXd y0;  // Starting multipliers (m) for a warm start, else empty.
    double time_limit_s = 0.0;
    std::chrono::steady_clock::time_point start;
    bool time_up = false;
    int iterations = 0;
    Eigen::VectorXd x;  // Outputs of finalize_solution.
    Eigen::VectorXd y;
    Eigen::VectorXd px;  // Workspace, n.
  };

  explicit QpTnlp(Data* data) : d_(data) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = d_->problem->n();
    m = d_->problem->m();
    nnz_jac_g = static_cast<Index>(d_->jacobian.rows.size());
    nnz_h_lag = static_cast<Index>(d_->hessian.rows.size());
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    std::fill(x_l, x_l + n, -2.0 * internal::kIpoptInfinity);
    std::fill(x_u, x_u + n, 2.0 * internal::kIpoptInfinity);
    for (Index i = 0; i < m; ++i) {
      g_l[i] = internal::ToIpoptBound(d_->problem->l(i));
      g_u[i] = internal::ToIpoptBound(d_->problem->u(i));
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_L,
                          Number* z_U, Index m, bool init_lambda,
                          Number* lambda) override {
    if (init_x) std::copy(d_->x0.data(), d_->x0.data() + n, x);
    // Free variables: their bound multipliers are zero.
    if (init_z) {
      std::fill(z_L, z_L + n, 0.0);
      std::fill(z_U, z_U + n, 0.0);
    }
    if (init_lambda) {
      if (d_->y0.size() == m) {
        std::copy(d_->y0.data(), d_->y0.data() + m, lambda);
      } else {
        std::fill(lambda, lambda + m, 0.0);
      }
    }
    return true;
  }

  bool eval_f(Index n, const Number* x, bool /*new_x*/, Number& obj_value) override {
    const Eigen::Map<const Eigen::VectorXd> xv(x, n);
    d_->px.noalias() = d_->P * xv;
    obj_value = 0.5 * xv.dot(d_->px) + d_->problem->q.dot(xv) + d_->problem->r;
    return true;
  }

  bool eval_grad_f(Index n, const Number* x, bool /*new_x*/, Number* grad_f) override {
    const Eigen::Map<const Eigen::VectorXd> xv(x, n);
    Eigen::Map<Eigen::VectorXd> g(grad_f, n);
    g.noalias() = d_->P * xv;
    g += d_->problem->q;
    return true;
  }

  bool eval_g(Index n, const Number* x, bool /*new_x*/, Index m, Number* g) override {
    const Eigen::Map<const Eigen::VectorXd> xv(x, n);
    Eigen::Map<Eigen::VectorXd> gv(g, m);
    if (m > 0) gv.noalias() = d_->A * xv;
    return true;
  }

  bool eval_jac_g(Index /*n*/, const Number* /*x*/, bool /*new_x*/, Index /*m*/,
                  Index nele_jac, Index* iRow, Index* jCol, Number* values) override {
    if (values == nullptr) {
      std::copy(d_->jacobian.rows.begin(), d_->jacobian.rows.end(), iRow);
      std::copy(d_->jacobian.cols.begin(), d_->jacobian.cols.end(), jCol);
    } else {
      const double* a = d_->A.valuePtr();
      for (Index k = 0; k < nele_jac; ++k) values[k] = a[d_->jacobian.value_index[k]];
    }
    return true;
  }

  bool eval_h(Index /*n*/, const Number* /*x*/, bool /*new_x*/, Number obj_factor,
              Index /*m*/, const Number* /*lambda*/, bool /*new_lambda*/, Index nele_hess,
              Index* iRow, Index* jCol, Number* values) override {
    if (values == nullptr) {
      std::copy(d_->hessian.rows.begin(), d_->hessian.rows.end(), iRow);
      std::copy(d_->hessian.cols.begin(), d_->hessian.cols.end(), jCol);
    } else {
      const double* p = d_->P.valuePtr();
      for (Index k = 0; k < nele_hess; ++k) {
        values[k] = obj_factor * p[d_->hessian.value_index[k]];
      }
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn /*status*/, Index n, const Number* x,
                         const Number* /*z_L*/, const Number* /*z_U*/, Index m,
                         const Number* /*g*/, const Number* lambda, Number /*obj_value*/,
                         const Ipopt::IpoptData* /*ip_data*/,
                         Ipopt::IpoptCalculatedQuantities* /*ip_cq*/) override {
    // Ipopt's Lagrangian is f + λᵀg, stationary at ∇f + Aᵀλ = 0: λ is the seam's y.
    d_->x = Eigen::Map<const Eigen::VectorXd>(x, n);
    d_->y = Eigen::Map<const Eigen::VectorXd>(lambda, m);
  }

  bool intermediate_callback(Ipopt::AlgorithmMode /*mode*/, Index iter,
                             Number /*obj_value*/, Number /*inf_pr*/, Number /*inf_du*/,
                             Number /*mu*/, Number /*d_norm*/,
                             Number /*regularization_size*/, Number /*alpha_du*/,
                             Number /*alpha_pr*/, Index /*ls_trials*/,
                             const Ipopt::IpoptData* /*ip_data*/,
                             Ipopt::IpoptCalculatedQuantities* /*ip_cq*/) override {
    d_->iterations = iter;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - d_->start)
            .count();
    if (elapsed > d_->time_limit_s) {
      d_->time_up = true;
      return false;
    }
    return true;
  }

 private:
  Data* d_;
};

class IpoptQpSolver final : public QpSolver {
 public:
  std::string_view id() const override { return "ipopt"; }

 protected:
  void DoSetup() override {
    // Ipopt's inertia-corrected factorization would find only a local minimum of a
    // non-convex QP and not say so: the explicit test (a shifted Cholesky factor of P,
    // far cheaper than Ipopt's own set-up) refuses such P here.
    if (std::string why = CheckPositiveSemidefinite(problem().P); !why.empty()) {
      RejectProblem(std::move(why));
      return;
    }
    data_.problem = &problem();
    data_.P = problem().P.ToSparse();
    data_.A =
        problem().m() > 0 ? problem().A.ToSparse() : SparseMatrixd(0, problem().n());
    data_.hessian = PatternOf(data_.P, /*lower_only=*/true);
    data_.jacobian = PatternOf(data_.A, /*lower_only=*/false);
    data_.px.resize(problem().n());
    warm_x_.resize(0);
    warm_y_.resize(0);
  }

  void DoUpdateVectors() override {}

  void DoUpdateMatrices() override {
    // Same sizes; the pattern of a dense matrix may change (exact zeros are dropped).
    const Eigen::VectorXd x = warm_x_;
    const Eigen::VectorXd y = warm_y_;
    DoSetup();
    warm_x_ = x;
    warm_y_ = y;
  }

  void DoWarmStart(const Eigen::VectorXd& x, const Eigen::VectorXd& y) override {
    if (x.size() > 0) warm_x_ = x;
    if (y.size() > 0) warm_y_ = y;
  }

  void DoSolve(QpResult* result) override {
    const QpSettings& s = settings();
    const int n = problem().n();
    const int m = problem().m();
    if (n == 0) {
      result->status = QpStatus::kSolved;
      result->x.resize(0);
      result->y = Eigen::VectorXd::Zero(m);
      return;
    }
    const auto start = std::chrono::steady_clock::now();
    const bool warm = s.warm_start && warm_x_.size() == n;
    const Eigen::VectorXd x0 = warm ? warm_x_ : Eigen::VectorXd::Zero(n);
    const Eigen::VectorXd y0 = warm && warm_y_.size() == m ? warm_y_ : Eigen::VectorXd();
    // Mehrotra's predictor-corrector is fast on convex QPs but has no restoration
    // phase (no infeasibility detection): when it stops without an answer, Ipopt's
    // default monotone method runs on with the time and iterations left.
    const int mehrotra_iterations = std::min(s.max_iterations, kMehrotraIterations);
    Run(/*mehrotra=*/true, mehrotra_iterations, s.time_limit_s, warm, x0, y0, result);
    int used = result->iterations;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    // Mehrotra's "diverging iterates" is not trusted (it diverges on some feasible
    // MPC problems): the monotone method confirms or refutes unboundedness.
    const bool answered =
        result->status == QpStatus::kSolved || result->status == QpStatus::kTimeLimit;
    if (!answered && used < s.max_iterations && elapsed < s.time_limit_s) {
      const QpResult first = *result;
      Run(/*mehrotra=*/false, s.max_iterations - used, s.time_limit_s - elapsed, warm, x0,
          y0, result);
      // An acceptable Mehrotra point beats a failed fallback.
      if (first.status == QpStatus::kSolvedInaccurate &&
          result->status != QpStatus::kSolved) {
        const int fallback_iterations = result->iterations;
        *result = first;
        result->iterations = fallback_iterations;
      }
      result->iterations += used;
    }
    if (s.warm_start && result->x.size() == n && result->x.allFinite() &&
        result->y.allFinite()) {
      warm_x_ = result->x;
      warm_y_ = result->y;
    }
  }

 private:
  // Mehrotra iterations before the monotone fallback.
  // (On the Maros-Meszaros dense subset it converges in at most 59 where it does.)
  static constexpr int kMehrotraIterations = 75;

  // One Ipopt run; fills status, message, x, y, iterations of *result.
  void Run(bool mehrotra, int max_iterations, double time_limit_s, bool warm,
           const Eigen::VectorXd& x0, const Eigen::VectorXd& y0, QpResult* result) {
    const QpSettings& s = settings();
    // One application per method: Mehrotra mode changes other options' defaults.
    Ipopt::SmartPtr<Ipopt::IpoptApplication>& app =
        mehrotra ? mehrotra_app_ : monotone_app_;
    std::string error;
    if (Ipopt::IsNull(app))
      app = internal::MakeIpoptApplication(s.verbose ? 5 : 0, &error);
    if (Ipopt::IsNull(app)) {
      result->status = QpStatus::kNumericalError;
      result->message = error;
      return;
    }
    Ipopt::OptionsList& o = *app->Options();
    o.SetIntegerValue("print_level", s.verbose ? 5 : 0);
    o.SetStringValue("hessian_constant", "yes");
    o.SetStringValue("jac_c_constant", "yes");
    o.SetStringValue("jac_d_constant", "yes");
    o.SetNumericValue("tol", s.eps_abs);
    o.SetNumericValue("constr_viol_tol", s.eps_abs);
    o.SetNumericValue("dual_inf_tol", s.eps_abs);
    // The duality gap sums the complementarity products: ask more of each.
    o.SetNumericValue("compl_inf_tol", 0.01 * s.eps_abs);
    o.SetIntegerValue("max_iter", max_iterations);
    // Solutions are judged on the original bounds: no relaxation of l ≤ Ax ≤ u.
    o.SetNumericValue("bound_relax_factor", 0.0);
    o.SetStringValue("mehrotra_algorithm", mehrotra ? "yes" : "no");
    o.SetNumericValue("max_cpu_time", std::isfinite(time_limit_s) ? time_limit_s : 1e6);
    internal::SetIpoptStartOptions(&o, warm);
    data_.x0 = x0;
    data_.y0 = y0;
    data_.time_limit_s = time_limit_s;
    data_.start = std::chrono::steady_clock::now();
    data_.time_up = false;
    data_.iterations = 0;
    data_.x.resize(0);
    data_.y.resize(0);
    Ipopt::SmartPtr<Ipopt::TNLP> tnlp = new QpTnlp(&data_);
    const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(tnlp);
    result->status = internal::StatusFromIpopt(status, data_.time_up, &result->message);
    result->iterations = data_.iterations;
    result->x = data_.x;
    result->y = data_.y;
  }

  QpTnlp::Data data_;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> mehrotra_app_;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> monotone_app_;
  Eigen::VectorXd warm_x_;
  Eigen::VectorXd warm_y_;
};

}  // namespace

std::unique_ptr<QpSolver> MakeIpoptSolver() { return std::make_unique<IpoptQpSolver>(); }

}  // namespace ampc
