// `ampc linearize`: local linear models at upright for each rho, as the LPV model file.

#include <cmath>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "ampc/common/input_error.h"
#include "ampc/core/systems/lpv_file.h"
#include "ampc/models/plant_parameters.h"
#include "ampc/models/robot_linearization.h"
#include "ampc/studies/cli/commands_internal.h"
#include "ampc/studies/engine/output_file.h"

namespace ampc::cli {

void CheckRhoGridOption(const std::vector<double>& rho, const PlantParameters& params) {
  const double m_last = params.link_masses.back();
  for (size_t i = 0; i < rho.size(); ++i) {
    if (!std::isfinite(rho[i]) || rho[i] < m_last) {
      throw InputError("", "--rho",
                       std::to_string(rho[i]) + " kg is below the last link's mass " +
                           std::to_string(m_last) +
                           " kg (rho = mass of the last link + payload)");
    }
    if (i > 0 && !(rho[i] > rho[i - 1])) {
      throw InputError("", "--rho", "values must be strictly increasing");
    }
  }
}

namespace {

struct LinearizeOptions {
  std::string plant;
  std::vector<double> rho;
  double ts = 0.01;
  std::string params_file;
  std::string out;
  bool quiet = false;
};

int RunLinearize(const LinearizeOptions& o) {
  CheckOutputFile(o.out, {o.params_file});
  const PlantParameters params = LoadParamsOption(o.params_file);
  if (!(std::isfinite(o.ts) && o.ts > 0.0)) throw InputError("", "--ts", "must be > 0");
  CheckRhoGridOption(o.rho, params);
  const LpvFile file = RobotLpvFile(ParsePlantFidelity(o.plant), params, o.rho, o.ts);
  WriteFileAtomically(o.out, [&file](std::ostream& out) { WriteLpvFile(out, file); });
  Note(o.quiet, "linearize: wrote " + std::to_string(file.points.size()) +
                    " local models to " + o.out);
  return 0;
}

}  // namespace

void RegisterLinearizeCommand(CLI::App& app, Action* action) {
  const auto [sub, o] =
      AddCommand(app, action, "linearize",
                 "Local linear models at upright for each rho (continuous "
                 "and discretized at Ts), written as the LPV model file",
                 &RunLinearize);
  AddPlantOption(sub, &o->plant);
  sub->add_option("--rho", o->rho,
                  "Grid of rho = mass of the last link + payload, kg, increasing (e.g. "
                  "0.2,0.3,0.4)")
      ->required()
      ->delimiter(',');
  AddTsOption(sub, &o->ts, "Sample time of the discrete models, s");
  AddParamsOption(sub, &o->params_file);
  AddOutOption(sub, &o->out, "LPV model file (YAML) to write");
  AddQuietFlag(sub, &o->quiet);
}

}  // namespace ampc::cli
