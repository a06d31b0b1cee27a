// A new QP backend on the seam (docs/qp-backends.md): a QpSolver subclass with its
// capability check and DoSetup/DoWarmStart/DoSolve. This one takes only equality
// constraints (rows with l = u) and solves the KKT system with Eigen's LU; the seam
// validates the data once and computes the objective, residuals and timings. It is
// checked against the registered active_set backend on the same problem.
//
//   build/release/examples/cpp/custom_qp_backend

#include <cmath>
#include <iostream>
#include <memory>

#include "ampc/solvers/qp/qp_solver.h"

namespace {

class KktEqualitySolver final : public ampc::QpSolver {
 public:
  std::string_view id() const override { return "kkt_equality"; }

 protected:
  ampc::QpCapability DoCanSolve(const ampc::QpProblem& p) const override {
    for (int i = 0; i < p.m(); ++i) {
      if (p.l(i) != p.u(i)) return {false, "only equality constraints (l = u)"};
    }
    return {};
  }
  void DoSetup() override {
    const ampc::QpProblem& p = problem();
    const int n = p.n(), m = p.m();
    Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(n + m, n + m);
    kkt.topLeftCorner(n, n) = p.P.ToDense();
    kkt.topRightCorner(n, m) = p.A.ToDense().transpose();
    kkt.bottomLeftCorner(m, n) = p.A.ToDense();
    lu_.compute(kkt);
  }
  void DoWarmStart(const Eigen::VectorXd&, const Eigen::VectorXd&) override {}
  void DoSolve(ampc::QpResult* result) override {
    const ampc::QpProblem& p = problem();
    Eigen::VectorXd rhs(p.n() + p.m());
    rhs << -p.q, p.l;
    const Eigen::VectorXd z = lu_.solve(rhs);
    result->x = z.head(p.n());
    result->y = z.tail(p.m());
    result->iterations = 1;
    result->status =
        z.allFinite() ? ampc::QpStatus::kSolved : ampc::QpStatus::kNumericalError;
  }

 private:
  Eigen::PartialPivLU<Eigen::MatrixXd> lu_;
};

}  // namespace

int main() {
  // min ½‖x‖² − x₀  s.t.  x₀ + x₁ + x₂ = 1, x₀ − x₂ = 0.
  ampc::QpProblem p;
  p.P = Eigen::MatrixXd(Eigen::MatrixXd::Identity(3, 3));
  p.q = Eigen::Vector3d(-1.0, 0.0, 0.0);
  Eigen::MatrixXd A(2, 3);
  A << 1, 1, 1, 1, 0, -1;
  p.A = A;
  p.l = p.u = Eigen::Vector2d(1.0, 0.0);

  KktEqualitySolver mine;
  const ampc::QpResult a = mine.Solve(p, ampc::QpSettings{});
  const ampc::QpResult b = ampc::MakeQpSolver("active_set")->Solve(p, ampc::QpSettings{});
  std::cout << mine.id() << ": " << ampc::to_string(a.status) << ", objective "
            << a.objective << ", dual residual " << a.dual_residual << "\n"
            << "active_set: " << ampc::to_string(b.status) << ", objective "
            << b.objective << "\n";
  // An inequality row is refused by the capability check, as an answer.
  ampc::QpProblem q = p;
  q.l(1) = -1.0;
  std::cout << "with an inequality: " << ampc::to_string(mine.Solve(q, {}).status)
            << "\n";
  const bool agree = a.status == ampc::QpStatus::kSolved &&
                     std::abs(a.objective - b.objective) < 1e-8 && a.dual_residual < 1e-9;
  return agree ? 0 : 1;
}
