#include "ampc/studies/export/export_controller.h"

#include <fstream>
#include <memory>
#include <stdexcept>

#include "ampc/common/input_error.h"
#include "ampc/common/number_text.h"
#include "ampc/studies/controllers/lqg_cascade.h"
#include "ampc/studies/controllers/mpc_cascade.h"
#include "ampc/studies/controllers/pid_cascade.h"
#include "ampc/studies/engine/output_file.h"

namespace ampc {

namespace {

// Why `name` cannot be exported ("" when it can).
std::string NotExportable(const std::string& name) {
  if (name == "pid_pid" || name == "lqg_lqg" || name == "ampc_lqg" || name == "mpc_lqg") {
    return "";
  }
  const std::string can = " (exportable: pid_pid, lqg_lqg, ampc_lqg, mpc_lqg)";
  if (name == "ampc_est_lqg") {
    return "controller 'ampc_est_lqg' is not exportable: it schedules its MPC on a "
           "payload estimator, which the C runtime does not carry (ampc_lqg schedules "
           "on the measured rho)" +
           can;
  }
  if (name == "nmpc_lqg" || name == "nmpc") {
    return "controller '" + name +
           "' cannot be exported: its nonlinear MPC solves a nonlinear program (Ipopt) "
           "every step, which has no dependency-free C form" +
           can;
  }
  if (name == "fbl_lqg") {
    return "controller 'fbl_lqg' is not exportable: its feedback linearization "
           "evaluates the robot's nonlinear model, which the C runtime does not carry" +
           can;
  }
  if (name == "exported") {
    return "controller 'exported' is an export already: export the controller it "
           "names" +
           can;
  }
  return "controller '" + name +
         "' is not exportable: only built-in cascades with a C runtime are (a "
         "Python-registered or any-plant controller has none)" +
         can;
}

ExportedLoop PidLoop(const PidController& c) {
  ExportedLoop l;
  l.kind = ExportedLoopKind::kPid;
  l.pid = c.settings();
  return l;
}

ExportedLoop LqgLoopOf(const LqgLoop& c) {
  ExportedLoop l;
  l.kind = ExportedLoopKind::kLqg;
  l.lqg = ExportLqgLoop(c);
  return l;
}

}  // namespace

std::vector<std::string> ExportableControllers() {
  return {"pid_pid", "lqg_lqg", "ampc_lqg", "mpc_lqg"};
}

ExportedCascade DescribeCascadeForExport(const StudyConfig& config,
                                         const std::string& name) {
  const std::string why = NotExportable(name);
  if (!why.empty()) throw InputError(config.source, "--controller", why);
  const ControllerSettings settings = config.Settings(name);
  ControllerContext context;
  context.plant = config.plant;
  context.ts = config.scenario.ts;
  context.torque_limit = config.scenario.torque_limit;
  const std::unique_ptr<CascadeController> built = settings.Build(context);
  ExportedCascade e;
  e.controller = name;
  e.ts = context.ts;
  e.torque_limit = context.torque_limit;
  if (const auto* pid = dynamic_cast<const PidCascade*>(built.get())) {
    e.kind = ExportedCascadeKind::kPidPid;
    e.outer = PidLoop(pid->outer());
    e.inner = PidLoop(pid->inner());
    e.outer_output_scale = pid->settings().outer_output_scale;
  } else if (const auto* lqg = dynamic_cast<const LqgCascade*>(built.get())) {
    e.kind = ExportedCascadeKind::kLqgLqg;
    e.outer = LqgLoopOf(lqg->outer());
    e.inner = LqgLoopOf(lqg->inner());
  } else if (const auto* mpc = dynamic_cast<const MpcCascade*>(built.get())) {
    if (mpc->estimator() != nullptr) {
      throw InputError(config.source, "--controller",
                       "controller '" + name +
                           "' schedules on a payload estimator, which the C runtime "
                           "does not carry");
    }
    e.kind =
        name == "mpc_lqg" ? ExportedCascadeKind::kMpcLqg : ExportedCascadeKind::kAmpcLqg;
    e.outer = LqgLoopOf(mpc->outer());
    e.inner = ExportMpcLoop(mpc->mpc());
  } else {
    throw InputError(config.source, "--controller",
                     "controller '" + name + "' did not build as the built-in cascade");
  }
  e.provenance = {"controller " + name + " (" + ControllerLabel(name) + ") of " +
                      (config.source.empty() ? std::string("the built-in study defaults")
                                             : "the study " + config.source),
                  "designed on the study's plant, sample time " + NumberText(e.ts) +
                      " s, torque limit " + NumberText(e.torque_limit) + " N*m"};
  return e;
}

std::vector<std::string> ExportController(const StudyConfig& config,
                                          const std::string& name, CPrecision precision,
                                          const std::filesystem::path& out) {
  OutputFolder::Check(out, ExportFileNames());
  const ExportedCascade cascade = DescribeCascadeForExport(config, name);
  const ExportedMemory memory = ExportMemoryOf(cascade, precision);
  if (memory.data + memory.state > kExportRamBudgetBytes) {
    throw InputError(config.source, "--controller",
                     "controller '" + name + "' in " + std::string(to_string(precision)) +
                         " needs about " + std::to_string(memory.data) +
                         " B of constant data + " + std::to_string(memory.state) +
                         " B of state, over the export's memory budget of " +
                         std::to_string(kExportRamBudgetBytes) +
                         " B (16 KiB RAM); shrink the grid, horizon or move blocks");
  }
  const std::vector<ExportedFile> files = GenerateCSources(cascade, precision);
  OutputFolder folder(out, ExportFileNames());
  std::vector<std::string> names;
  for (const ExportedFile& f : files) {
    std::ofstream stream(folder.staging() / f.name, std::ios::binary);
    stream << f.text;
    stream.close();
    if (!stream) {
      throw std::runtime_error("cannot write " + (folder.staging() / f.name).string());
    }
    names.push_back(f.name);
  }
  folder.Publish();
  return names;
}

}  // namespace ampc
