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
  CheckOutputFile(o.out);
  const PlantParameters params = LoadParamsOption(o.params_file);
  if (!(std::isfinite(o.ts) && o.ts > 0.0)) throw InputError("", "--ts", "must be > 0");
  const double m_last = params.link_masses.back();
  for (size_t i = 0; i < o.rho.size(); ++i) {
    if (!std::isfinite(o.rho[i]) || o.rho[i] < m_last) {
      throw InputError("", "--rho",
                       std::to_string(o.rho[i]) + " kg is below the last link's mass " +
                           std::to_string(m_last) +
                           " kg (rho = mass of the last link + payload)");
    }
    if (i > 0 && !(o.rho[i] > o.rho[i - 1])) {
      throw InputError("", "--rho", "values must be strictly increasing");
    }
  }
  const PlantFidelity plant = ParsePlantFidelity(o.plant);
  const RobotLpvGrid grid = BuildLpvGrid(plant, params, o.rho, o.ts);
  LpvFile file;
  file.parameter = "rho";
  file.ts = o.ts;
  file.source = std::string("ampc linearize --plant ") + ToString(plant) +
                ": upright equilibrium (theta_cog = 0), automatic differentiation, ZOH";
  file.states = StateNames(plant, params);
  file.inputs = {"tau_w"};
  file.outputs = {"x", "theta_cog"};
  for (const RobotLinearization& lin : grid.points) {
    LpvFilePoint p;
    p.rho = lin.rho;
    p.continuous = lin.continuous;
    p.discrete = lin.discrete;
    p.x_op = lin.x_op;
    p.u_op = lin.u_op;
    file.points.push_back(std::move(p));
  }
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
