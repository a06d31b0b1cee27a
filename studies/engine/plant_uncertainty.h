#pragma once

/// @file
/// Plant-parameter uncertainty: a relative uniform spread per parameter and the
/// deterministic draw of a perturbed plant from it. One code for the sweep's Monte Carlo
/// draws (`monte_carlo.plant`, sweep.h) and the study's runs over seeds (section
/// `uncertainty`, study_config.h).

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "ampc/models/plant_parameters.h"
#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/engine/scenario.h"

namespace YAML {
class Node;
}  // namespace YAML

namespace ampc {

/// Relative uniform spread per plant parameter, (name, s) with s in [0, 1), in the order
/// of PlantSpreadParameters(): each value (each list element on its own) is multiplied
/// by 1 + s·U(−1, 1). Empty: no perturbation.
using PlantSpread = std::vector<std::pair<std::string, double>>;

/// The plant parameters a spread may perturb, in the order they are drawn: base_mass,
/// wheel_inertia, wheel_radius, friction_x, friction_theta0, link_masses, link_lengths,
/// servo_kp, servo_kd.
std::vector<std::string> PlantSpreadParameters();

/// `nominal` perturbed by `spread`, drawn from the stream (seed, draw) of a SplitMix64
/// generator (the same bytes on every platform): the same (seed, draw) gives the same
/// plant. With an empty spread, `nominal` itself.
PlantParameters DrawPlant(const PlantParameters& nominal, const PlantSpread& spread,
                          std::uint64_t seed, std::uint64_t draw);

/// Reads a spread mapping {NAME: s, ...} at `field` (e.g. "monte_carlo.plant").
/// @throws InputError(file, field[.NAME], problem) for unknown names and spreads
///         outside [0, 1).
PlantSpread ParsePlantSpread(const YAML::Node& node, const std::string& file,
                             const std::string& field);

/// The spread as a YAML flow mapping: "{link_masses: 0.1, link_lengths: 0.1}" ("{}"
/// when empty), read back by ParsePlantSpread.
std::string PlantSpreadYaml(const PlantSpread& spread);

/// The spread in words: "link masses ±10 %, link lengths ±10 %" ("" when empty).
std::string PlantSpreadText(const PlantSpread& spread);

/// The values a spread perturbs, one (column name, value) per scalar and per list
/// element ("base_mass", "link_masses.0", ...), for the parameters in `spread`.
std::vector<std::pair<std::string, double>> SpreadValues(const PlantParameters& plant,
                                                         const PlantSpread& spread);

/// Checks that fixed-step RK4 at integration.dt is stable on `plant` (a drawn plant may
/// be stiffer than the nominal one): for the scenario's fidelity linearized at upright
/// with each of its payloads, every pole λ must satisfy |R(λ·dt)| ≤ 1, R the RK4
/// stability polynomial 1 + z + z²/2 + z³/6 + z⁴/24. Beyond it RK4 does not diverge to
/// NaN but settles on a spurious motion (e.g. a saturated runaway). Nothing to check
/// for rk45.
/// @throws std::invalid_argument naming the fastest pole, |λ|·dt and the remedy.
void CheckRk4Stable(const PlantParameters& plant, const Scenario& scenario,
                    const PlantIntegration& integration);

}  // namespace ampc
