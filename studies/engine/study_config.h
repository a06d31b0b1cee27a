#pragma once

/// @file
/// The study configuration: the scenario, the plant, the controllers to run, and each
/// controller's section (its fields come from the controller table, registry.h). The
/// `paper` scenario, the default plant and the built-in controllers' defaults are the
/// defaults; a file overrides any part of them.

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "ampc/models/plant_parameters.h"
#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/engine/plant_uncertainty.h"
#include "ampc/studies/engine/scenario.h"

namespace ampc {

/// The controllers of the paper study, in the order it reports them: the four cascades
/// and the fixed-model MPC (pid_pid, lqg_lqg, fbl_lqg, ampc_lqg, mpc_lqg).
std::vector<std::string> PaperControllers();

/// Section `tuning`: how `ampc autotune` and `ampc study fair` search (the same for every
/// controller, so that the comparison is fair).
struct TuningSettings {
  std::string plant = "rigid";  ///< Fidelity the candidates run on (full or rigid).
  /// Evaluations per controller and restart, ≥ 2, when budget_per_parameter is 0.
  int budget = 500;
  /// Evaluations per tuned parameter and restart (the same effort per dimension for
  /// every controller); 0: `budget` for every controller. Wins over `budget` when > 0;
  /// a file that sets `budget` alone sets it to 0.
  int budget_per_parameter = 40;
  std::string global = "direct_l";         ///< direct_l, crs2, esch, isres or none.
  std::string local = "bobyqa";            ///< bobyqa, sbplx, neldermead or none.
  double global_share = 0.5;               ///< Share of the budget for the global stage.
  std::vector<std::uint64_t> seeds = {1};  ///< Noise seeds each candidate runs with.
  /// Payload schedules each candidate runs with (empty: the scenario's alone).
  std::vector<HeldSchedule> payloads;
  std::string robust = "mean";   ///< Cost over seeds × payloads: mean or worst.
  double w_theta = 10.0;         ///< Weight of IAE_θ (m per rad).
  double w_u = 0.01;             ///< Weight of ISCI (m·s per N²·m²·s).
  double fall_penalty = 1000.0;  ///< Penalty of a fall (×(2 − t_fall/T)).
  std::uint64_t seed = 1;        ///< Seed of the stochastic global algorithms.
  int restarts = 2;              ///< Independent searches per controller, ≥ 1.
  /// Relative spread of the restarts' tuned costs, (max − min)/min, beyond which a
  /// controller's tuning is "not converged".
  double restart_margin = 0.02;
  /// A tuned parameter within this share of its search box (unit coordinates) of a
  /// bound is reported at that bound.
  double bound_tolerance = 0.01;
  /// `study fair`: > 1 re-tunes a controller whose parameters end at a bound in a box
  /// widened by this factor on those sides; 1: no re-run.
  double widen = 1.0;
  /// `study fair`: the noise seeds of the evaluation on the tuning scenario (disjoint
  /// from `seeds`).
  std::vector<std::uint64_t> evaluation_seeds = {2, 3, 4, 5, 6};

  bool operator==(const TuningSettings&) const = default;  ///< Field by field.
};

/// Margins of practical equivalence of the claims, per metric, relative to the mean of
/// the controller a claim compares against (docs/paper-study.md, "Claims").
struct ClaimMargins {
  double iae_x = 0.05;          ///< Position IAE: 5 %.
  double ise_x = 0.10;          ///< Position ISE (quadratic: ≈ 5 % of the RMS error).
  double payload_iae_x = 0.05;  ///< Position IAE over the payload windows: 5 %.
  double isci = 0.10;  ///< Control effort ISCI (quadratic: ≈ 5 % of RMS torque).

  bool operator==(const ClaimMargins&) const = default;  ///< Field by field.
};

/// Section `claims`: how the report judges the claims.
struct ClaimSettings {
  ClaimMargins margins;  ///< `claims.margins`, each in [0, 1].

  bool operator==(const ClaimSettings&) const = default;  ///< Field by field.
};

/// Section `uncertainty`: what the runs over seeds (`ampc study paper --seeds`) draw
/// besides the sensor noise.
struct UncertaintySettings {
  /// Relative uniform spread per plant parameter, the keys and draw of the sweep's
  /// `monte_carlo.plant` (plant_uncertainty.h). Seed s runs on DrawPlant(plant, this, s,
  /// 0), the same plant for every controller; the controllers are still designed on the
  /// nominal plant. Empty: every seed runs on the nominal plant (sensor noise only).
  PlantSpread plant;

  bool operator==(const UncertaintySettings&) const = default;  ///< Field by field.
};

/// Section `held_out`: the fair study's held-out scenario, each field of `scenario:`
/// given here or derived from the configuration's scenario (HeldOutScenarioOf), and its
/// evaluation seeds.
struct HeldOutSettings {
  /// The fields the file gives; unset ones are derived.
  ///@{
  std::optional<double> duration, ts, torque_limit;
  std::optional<std::string> plant;
  std::optional<std::vector<double>> initial_deg;
  std::optional<HeldSchedule> reference, payload;
  std::optional<SensorNoise> noise;
  ///@}
  /// Noise seeds of the evaluation on the held-out scenario (disjoint from tuning.seeds).
  std::vector<std::uint64_t> seeds = {101, 102, 103, 104, 105};
};

/// Everything a study needs to know.
struct StudyConfig {
  Scenario scenario = PaperScenario();  ///< Section `scenario`.
  /// Section `plant`: the robot. Controllers are designed on it with its `payload` as
  /// the nominal one; the simulated payload follows scenario.payload and the torque
  /// limit is scenario.torque_limit.
  PlantParameters plant;
  std::vector<std::string> controllers = PaperControllers();  ///< Run in this order.
  /// Controller sections that differ from (or were read over) the defaults, by name.
  std::map<std::string, ControllerSettings> sections;
  TuningSettings tuning;     ///< Section `tuning`.
  ClaimSettings claims;      ///< Section `claims`.
  HeldOutSettings held_out;  ///< Section `held_out` (the fair study's).
  /// Section `simulation`: how the plant is integrated (integrator rk4 | rk45, dt, rtol).
  /// RK4 at 1 ms suits the nominal robot; a much stiffer arm (e.g. shorter links) needs a
  /// smaller step, or rk45.
  PlantIntegration integration;
  UncertaintySettings uncertainty;  ///< Section `uncertainty` (none by default).
  std::string source;  ///< The file it was read from ("" for the built-in defaults).

  /// The section of `name`: the one read, else the controller's defaults.
  /// @throws InputError for a controller that is not registered.
  ControllerSettings Settings(const std::string& name) const;

  /// Field by field (the sections compared by value).
  bool operator==(const StudyConfig& other) const;
};

/// The held-out scenario of `config`: the fields held_out gives, the others derived from
/// config.scenario (duration T, largest |x_ref| A, largest payload P, first initial
/// angle θ₀): duration 0.75·T; references 0, −A/2 at T/40, 1.5·A at 0.225·T, 0 at
/// 0.55·T (backwards first, a longer trip); payload 0.75·P at 0.4·T, 0.25·P at 0.475·T
/// (picked up, partly put down); θ₀ × 1.5; sample time, plant, noise and torque limit
/// as the scenario's. Derived numbers are rounded to 9 significant digits. For the
/// paper scenario: 150 s, [[0, 0], [5, −0.5], [45, 1.5], [110, 0]], [[0, 0], [80,
/// 0.15], [95, 0.05]], θ₀ = −15°.
Scenario HeldOutScenarioOf(const StudyConfig& config);

/// Checks that with `simulation: {compute: model}` every configured controller has a
/// time (its entry or `default`).
/// @throws InputError(file, "simulation.compute_time", naming the controller).
void CheckComputeTimes(const StudyConfig& config, const std::string& file);

/// Reads a study configuration file over the defaults.
/// @throws InputError naming the file, the field and the problem (unknown keys
///         included), for a file that cannot be read or holds bad values.
StudyConfig LoadStudyConfig(const std::filesystem::path& path);

/// The same from YAML text; `origin` names it in error messages.
/// @throws InputError as LoadStudyConfig.
StudyConfig ParseStudyConfig(const std::string& yaml_text, const std::string& origin);

/// The whole configuration as YAML that ParseStudyConfig reads back to an equal one:
/// scenario, plant, controllers, and the section of every listed controller (and of any
/// other section held), every field written, numbers in shortest round-trip form.
std::string StudyConfigYaml(const StudyConfig& config);

/// One controller section as YAML (key paths as nested maps), indented by `indent`
/// spaces.
std::string ControllerSettingsYaml(const ControllerSettings& settings, int indent = 0);

/// The section of controller `name` from YAML text over its defaults (the defaults for
/// empty or null text), read and validated as a study file's `NAME: {...}` section.
/// @throws InputError(file, "NAME.KEY", problem) as LoadStudyConfig.
ControllerSettings ParseControllerSection(const std::string& yaml_text,
                                          const std::string& file,
                                          const std::string& name);

}  // namespace ampc
