#pragma once

/// @file
/// A closed-loop identification experiment: a controller stabilises the plant on a
/// scenario (its reference, payload schedule and sensor noise), with an excitation
/// signal (excitation.h) added to the wheel torque and/or the position reference. The
/// run returns the closed loop's trace in memory; the log file is written after.

#include "ampc/models/plant_parameters.h"
#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/engine/scenario.h"
#include "ampc/studies/experiments/excitation.h"

namespace ampc {

/// The excitation of an experiment; a signal of kind kNone is not added.
struct ExcitationExperiment {
  ExcitationSettings torque;     ///< Added to the controller's torque command, N·m.
  ExcitationSettings reference;  ///< Added to the position reference, m.
};

/// Runs the experiment: the reference signal added to the scenario's reference, the
/// controller built for `plant` at the scenario's sample time and torque limit, the
/// torque signal added to its command (within the torque limit), and the closed loop
/// run on `plant` for the scenario's duration. The signals have one sample per control
/// step; the reference's settings are used as given (seed included).
/// @throws std::invalid_argument for an invalid excitation or scenario; what
///         ControllerSettings::Build and RunClosedLoop throw.
ClosedLoopResult RunExcitationExperiment(const ControllerSettings& controller,
                                         Scenario scenario, const PlantParameters& plant,
                                         const ExcitationExperiment& excitation,
                                         const PlantIntegration& integration = {},
                                         const QpCapture& capture = {});

}  // namespace ampc
