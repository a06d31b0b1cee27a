// A downstream program: links the installed ampc and uses its core and solvers.
#include <cstdio>

#include <ampc/core/systems/lpv_model.h>
#include <ampc/core/systems/state_space.h>
#include <ampc/solvers/qp/qp_solver.h>
#include <ampc/version.h>

int main() {
  Eigen::MatrixXd a(1, 1), b(1, 1), c(1, 1);
  a << 1.0;
  b << 1.0;
  c << 1.0;
  ampc::LpvModel lpv("rho", {{0.0, ampc::MakeStateSpace(a, b, c, {}, 0.1), {}, {}},
                             {1.0, ampc::MakeStateSpace(3 * a, b, c, {}, 0.1), {}, {}}});
  const ampc::StateSpace mid = lpv.At(0.5);
  std::printf("ampc %s: A(0.5) = %g, %zu QP backends known\n", AMPC_VERSION_STRING,
              mid.A(0, 0), ampc::ListQpSolvers().size());
  return mid.A(0, 0) == 2.0 ? 0 : 1;
}
