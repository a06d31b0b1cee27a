#pragma once

// Registration of the `ampc` subcommands; private to the studies module. Each
// subcommand lives in its own cmd_NAME.cc and adds itself to the app here.

#include <functional>

#include <CLI/CLI.hpp>

namespace ampc::cli {

/// The action a subcommand runs after parsing; returns the exit status.
using Action = std::function<int()>;

/// Adds every subcommand to `app`; `*action` is set to the one the user chose.
void RegisterCommands(CLI::App& app, Action* action);

}  // namespace ampc::cli

namespace ampc::cli {

// One registration function per subcommand (defined in cmd_NAME.cc).
void RegisterSolversCommand(CLI::App& app, Action* action);
void RegisterQpBenchCommand(CLI::App& app, Action* action);

}  // namespace ampc::cli
