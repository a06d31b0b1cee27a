#pragma once

/// @file
/// studies/cli/: the `ampc` command. It parses the command line and prints; the work is
/// done by library functions of the other studies/ folders, identification/ and solvers/.
/// ampc_main.cc is the program, cli.cc the top-level parser (this file), one cmd_*.cc per
/// subcommand (study, simulate, linearize, identify, autotune, sweep, qp-bench, solvers)
/// and commands.cc the options they share.
///
/// The `ampc` command line: subcommands in the CLI11 style.

namespace ampc {

/// Runs the `ampc` command with the given arguments and returns its exit status:
/// 0 on success, 2 on bad usage or bad input (one line on standard error naming the
/// file, field and problem), 1 on any other failure.
int RunAmpc(int argc, char** argv);

}  // namespace ampc
