#pragma once

// The rows of the built-in controllers, each defined beside its cascade (not installed).

#include "ampc/core/loops/lqg_loop.h"
#include "ampc/studies/controllers/registry.h"

namespace ampc {

ControllerDefinition PidPidController();      // pid_cascade.cc
ControllerDefinition LqgLqgController();      // lqg_cascade.cc
ControllerDefinition FblLqgController();      // fbl_cascade.cc
ControllerDefinition AmpcLqgController();     // mpc_cascade.cc
ControllerDefinition MpcLqgController();      // mpc_cascade.cc
ControllerDefinition AmpcEstLqgController();  // mpc_cascade.cc
ControllerDefinition NmpcLqgController();     // nmpc_cascade.cc

/// The default weights of the LQG position loop the LQG-based cascades share
/// (lqg_cascade.cc).
LqgLoopSettings DefaultLqgPositionLoop();

}  // namespace ampc
