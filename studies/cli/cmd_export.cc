// `ampc export`: a study's controller as a self-contained C99 library (docs/export.md).

#include <iostream>
#include <string>
#include <vector>

#include "ampc/studies/cli/commands_internal.h"
#include "ampc/studies/export/export_controller.h"

namespace ampc::cli {
namespace {

struct ExportOptions {
  std::string config;
  std::string controller;
  std::string precision = "double";
  std::string out;
  bool quiet = false;
};

int RunExport(const ExportOptions& o) {
  const CPrecision precision = ParseCPrecision(o.precision, "--precision");
  const StudyConfig config = o.config.empty() ? StudyConfig{} : LoadStudyConfig(o.config);
  const std::vector<std::string> files =
      ExportController(config, o.controller, precision, o.out);
  std::string list;
  for (const std::string& f : files) list += (list.empty() ? "" : " ") + f;
  Note(o.quiet, "ampc export: " + o.controller + " (" +
                    std::string(to_string(precision)) + ") written to " + o.out + ": " +
                    list);
  return 0;
}

}  // namespace

void RegisterExportCommand(CLI::App& app, Action* action) {
  auto [sub, o] = AddCommand<ExportOptions>(
      app, action, "export",
      "Write a study's controller as dependency-free C99 (one header, a few sources)",
      RunExport);
  AddConfigOption(sub, &o->config,
                  "Study configuration whose controller section (tuned files included) "
                  "is exported (default: the built-in study)");
  sub->add_option("--controller", o->controller,
                  "The controller to export (pid_pid, lqg_lqg, ampc_lqg, mpc_lqg)")
      ->required();
  sub->add_option("--precision", o->precision,
                  "Number type of the C code: double or float")
      ->check(CLI::IsMember({"double", "float"}));
  AddOutOption(sub, &o->out, "folder of the C sources (written whole or not at all)");
  AddQuietFlag(sub, &o->quiet);
}

}  // namespace ampc::cli
