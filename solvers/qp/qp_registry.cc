#include <sstream>
#include <stdexcept>

#include "ampc/solvers/active_set/active_set_solver.h"
#include "ampc/solvers/admm/admm_solver.h"
#include "ampc/solvers/ipm/ipm_solver.h"
#include "ampc/solvers/nlp/ipopt_solver.h"
#include "ampc/solvers/qp/qp_solver.h"

namespace ampc {

namespace {

struct Entry {
  const char* id;
  const char* description;
  std::unique_ptr<QpSolver> (*make)();  // nullptr: not available in this build.
};

// The one explicit list of backends. A backend that is not built yet keeps its entry
// with a null factory, so that it answers "not available" instead of vanishing.
const Entry kBackends[] = {
    {"active_set", "dense dual active-set method (Goldfarb-Idnani), warm-startable",
     MakeActiveSetSolver},
    {"admm", "OSQP-style ADMM on a sparse quasi-definite KKT system (SuiteSparse)",
     MakeAdmmSolver},
    {"ipm",
     "proximal primal-dual interior point (PIQP-style), sparse LDL or dense Cholesky KKT",
     MakeIpmSolver},
    {"ipopt", "interior point (Ipopt) on the QP posed as a TNLP", &MakeIpoptSolver},
};

}  // namespace

std::vector<QpSolverInfo> ListQpSolvers() {
  std::vector<QpSolverInfo> list;
  for (const Entry& e : kBackends)
    list.push_back({e.id, e.description, e.make != nullptr});
  return list;
}

std::unique_ptr<QpSolver> MakeQpSolver(std::string_view id) {
  std::ostringstream known;
  for (const Entry& e : kBackends) {
    if (id == e.id) {
      if (e.make == nullptr) {
        throw std::invalid_argument("QP backend '" + std::string(id) +
                                    "' is not available in this build");
      }
      return e.make();
    }
    known << (known.tellp() > 0 ? ", " : "") << e.id;
  }
  throw std::invalid_argument("unknown QP backend '" + std::string(id) +
                              "' (known: " + known.str() + ")");
}

}  // namespace ampc
