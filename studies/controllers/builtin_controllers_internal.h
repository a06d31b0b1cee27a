#pragma once

// The rows of the built-in controllers, each defined beside its cascade (not installed).

#include "ampc/core/loops/lqg_loop.h"
#include "ampc/models/plant_parameters.h"
#include "ampc/studies/controllers/payload_estimator.h"
#include "ampc/studies/controllers/registry.h"

namespace ampc {

ControllerDefinition PidPidController();       // pid_cascade.cc
ControllerDefinition LqgLqgController();       // lqg_cascade.cc
ControllerDefinition FblLqgController();       // fbl_cascade.cc
ControllerDefinition AmpcLqgController();      // mpc_cascade.cc
ControllerDefinition MpcLqgController();       // mpc_cascade.cc
ControllerDefinition AmpcEstLqgController();   // mpc_cascade.cc
ControllerDefinition NmpcLqgController();      // nmpc_cascade.cc
ControllerDefinition GenericLqgController();   // generic_lqg.cc
ControllerDefinition GenericMpcController();   // generic_mpc.cc
ControllerDefinition GenericAmpcController();  // generic_mpc.cc
ControllerDefinition GenericNmpcController();  // generic_nmpc.cc
ControllerDefinition GenericPidController();   // generic_pid.cc

/// The row of `exported`: an `ampc export` folder compiled and run (exported_cascade.cc).
ControllerDefinition ExportedCascadeController();

/// The default weights of the LQG position loop the LQG-based cascades share
/// (lqg_cascade.cc).
LqgLoopSettings DefaultLqgPositionLoop();

/// The payload estimator ampc_est_lqg builds for `plant` (its arm posture and masses):
/// the locked-arm table over [rho_lo, rho_hi] at 17 points, at sample time `ts`, starting
/// at the plant's nominal ρ clamped into that range; the other fields their defaults
/// (mpc_cascade.cc).
PayloadEstimatorSettings MakePayloadEstimatorSettings(const PlantParameters& plant,
                                                      double rho_lo, double rho_hi,
                                                      double ts);

}  // namespace ampc
