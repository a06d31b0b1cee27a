#include "ampc/studies/commands_internal.h"

namespace ampc::cli {

void RegisterCommands(CLI::App& app, Action* action) {
  RegisterSolversCommand(app, action);
  RegisterSimulateCommand(app, action);
  RegisterLinearizeCommand(app, action);
  RegisterStudyCommand(app, action);
  RegisterQpBenchCommand(app, action);
  RegisterIdentifyCommand(app, action);
}

}  // namespace ampc::cli
