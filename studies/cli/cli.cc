#include "ampc/studies/cli/cli.h"

#include <exception>
#include <iostream>
#include <string>
#include <vector>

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

// The first argument of argv that is neither a command of `app` nor a long option of the
// commands chosen (a typo CLI11 reports as a missing required option instead), or "".
std::string UnknownArgument(CLI::App& app, int argc, char** argv) {
  std::vector<CLI::App*> chain{&app};
  while (!chain.back()->get_subcommands().empty()) {
    chain.push_back(chain.back()->get_subcommands().front());
  }
  const auto known_option = [&](const std::string& name) {
    for (CLI::App* a : chain) {
      if (a->get_option_no_throw(name) != nullptr) return true;
    }
    return false;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--") break;
    if (arg.rfind("--", 0) == 0) {
      if (!known_option(arg.substr(0, arg.find('='))))
        return arg.substr(0, arg.find('='));
    } else if (i == 1 && arg.rfind("-", 0) != 0 && chain.size() == 1 &&
               app.get_subcommands([&](CLI::App* c) { return c->check_name(arg); })
                   .empty()) {
      return arg;  // not a command
    }
  }
  return "";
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
    // Bad usage reads as every other refusal: one line, `ampc: ` first, exit 2. CLI11
    // checks required options before unknown arguments; a typo is the likelier cause
    // (`--ot DIR` reads as "--out is required"), so it is named instead.
    std::string message = e.what();
    if (dynamic_cast<const CLI::RequiredError*>(&e) != nullptr) {
      if (const std::string unknown = UnknownArgument(app, argc, argv);
          !unknown.empty()) {
        message = "The following argument was not expected: " + unknown;
      }
    }
    std::cerr << "ampc: " << OneLine(message) << " (ampc --help lists the options)\n";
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
