#include <iostream>

#include "ampc/solvers/qp/qp_solver.h"
#include "ampc/studies/cli/commands_internal.h"

namespace ampc::cli {

void RegisterSolversCommand(CLI::App& app, Action* action) {
  CLI::App* sub = app.add_subcommand("solvers", "List the QP backends of this build");
  sub->callback([action] {
    *action = [] {
      for (const QpSolverInfo& info : ListQpSolvers()) {
        std::cout << info.id << (info.available ? "" : " (not available)") << ": "
                  << info.description << "\n";
      }
      return 0;
    };
  });
}

}  // namespace ampc::cli
