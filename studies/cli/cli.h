#pragma once

/// @file
/// The `ampc` command line: subcommands in the CLI11 style.

namespace ampc {

/// Runs the `ampc` command with the given arguments and returns its exit status:
/// 0 on success, 2 on bad usage or bad input (one line on standard error naming the
/// file, field and problem), 1 on any other failure.
int RunAmpc(int argc, char** argv);

}  // namespace ampc
