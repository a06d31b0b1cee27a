#include "ampc/studies/cli/cli.h"

#include <exception>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "ampc/common/input_error.h"
#include "ampc/studies/cli/commands_internal.h"
#include "ampc/studies/engine/interrupt.h"
#include "ampc/version.h"

namespace ampc {
namespace {

// `text` on one line: control characters (a newline a parser quoted from the input,
// say) as \xNN.
std::string OneLine(const std::string& text) {
  std::string s;
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      static const char* const kHex = "0123456789abcdef";
      s += "\\x";
      s += kHex[u >> 4];
      s += kHex[u & 15];
    } else {
      s += c;
    }
  }
  return s;
}

}  // namespace

int RunAmpc(int argc, char** argv) {
  CLI::App app{"ampc: adaptive model predictive control research toolkit"};
  app.set_version_flag("--version", std::string("ampc ") + AMPC_VERSION_STRING);
  app.require_subcommand(1);
  cli::Action action;
  cli::RegisterCommands(app, &action);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // Bad usage reads as every other refusal: one line, `ampc: ` first, exit 2.
    std::cerr << "ampc: " << OneLine(e.what()) << " (ampc --help lists the options)\n";
    return 2;
  }
  InterruptHandler on_signal;  // SIGINT/SIGTERM stop the work in order (interrupt.h)
  try {
    return action ? action() : 2;
  } catch (const Interrupted& e) {
    std::cerr << "ampc: interrupted by " << e.signal_name()
              << "; temporary files removed, no output replaced"
              << (e.resume().empty() ? "" : "; " + e.resume()) << "\n";
    return e.exit_status();
  } catch (const InputError& e) {
    std::cerr << "ampc: " << OneLine(e.what()) << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "ampc: error: " << OneLine(e.what()) << "\n";
    return 1;
  }
}

}  // namespace ampc
