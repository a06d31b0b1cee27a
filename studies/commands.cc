#include "ampc/studies/commands_internal.h"

namespace ampc::cli {

void RegisterCommands(CLI::App& app, Action* action) {
  RegisterSolversCommand(app, action);
  RegisterQpBenchCommand(app, action);
}

}  // namespace ampc::cli
