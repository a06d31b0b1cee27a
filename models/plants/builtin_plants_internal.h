#pragma once

/// @file
/// The built-in rows of the plant table (plant.cc lists them in this order), one per
/// file of models/plants/. Internal: not installed.

#include "ampc/models/plants/plant.h"

namespace ampc {

/// The paper's robot: fidelities "full", "rigid", "pendulum" (robot_plant.cc).
PlantDefinition RobotPlantDefinition();
/// The cart-pole of Barto, Sutton & Anderson 1983 (cart_pole.cc).
PlantDefinition CartPolePlantDefinition();
/// The planar quadrotor with a payload (planar_quadrotor.cc).
PlantDefinition PlanarQuadrotorPlantDefinition();
/// The quadruple-tank process of Johansson 2000 (quadruple_tank.cc).
PlantDefinition QuadrupleTankPlantDefinition();

}  // namespace ampc
