#pragma once

/// @file
/// The study configuration (spec/interfaces.md, "Study configuration"): the scenario,
/// the controllers to run, and each controller's parameter section. The `paper` scenario
/// is the default; a file overrides any part of it.

#include <filesystem>
#include <string>
#include <vector>

#include "ampc/core/fbl_cascade.h"
#include "ampc/core/lqg_loop.h"
#include "ampc/core/pid_cascade.h"
#include "ampc/studies/scenario.h"

namespace ampc {

/// Section `lqg_lqg`: the weights of both loops (paper Table 3). The design models are
/// made by the study from the plant (see paper_study.h).
struct LqgStudySettings {
  LqgLoopSettings inner;          ///< θ loop: q per (θ, θ̇), qi, r, qn per state, rn.
  LqgLoopSettings outer;          ///< x loop: q per (x, ẋ), qi, r, qn per state, rn.
  double theta_ref_limit = 0.35;  ///< |θ_ref| bound, rad.
};

/// Section `fbl_lqg`: FBL gains (paper Table 5), its Kalman filter, and the LQG
/// position loop (paper Table 6).
struct FblStudySettings {
  double k = 10.0;                                         ///< Error stiffness, 1/s².
  double alpha = 0.1;                                      ///< Error damping, 1/s.
  Eigen::VectorXd qn = Eigen::VectorXd::Constant(1, 1.0);  ///< Filter process noise.
  double rn = 1.0;                                         ///< Filter measurement noise.
  LqgLoopSettings outer;                                   ///< Position loop.
  double theta_ref_limit = 0.35;                           ///< |θ_ref| bound, rad.
};

/// Sections `ampc_lqg` and `mpc_lqg`: the MPC inner loop (paper Table 8 and eq. 23–26)
/// and the LQG position loop. mpc_lqg runs the same controller on the single local model
/// at the nominal ρ, not adapted.
struct MpcStudySettings {
  int prediction_horizon = 10;      ///< p (Table 8).
  int control_horizon = 2;          ///< m (Table 8).
  double output_weight = 100.0;     ///< w^y on θ (rad).
  double input_weight = 0.0;        ///< w^u on τ (N·m).
  double input_rate_weight = 0.1;   ///< w^Δu on Δτ (N·m).
  double theta_bound = 0.5;         ///< Soft bound |θ| ≤ theta_bound, rad (eq. 24).
  double slack_weight = 1e5;        ///< ρ_ε.
  double state_noise = 1e-4;        ///< TVKF: variance of the noise on each plant state.
  double disturbance_noise = 1e-2;  ///< TVKF: variance of the disturbance increments.
  double measurement_noise = 1e-6;  ///< TVKF: variance of the θ measurement, rad².
  std::string backend = "active_set";     ///< QP backend (MakeQpSolver id).
  std::string formulation = "condensed";  ///< condensed | sparse.
  /// Absolute tolerance of each QP, > 0. Tight, so that the moves do not depend on the
  /// backend or formulation beyond 1e-6 N·m.
  double qp_tolerance = 1e-9;
  std::vector<double> rho_grid = {0.2, 0.3, 0.4};  ///< LPV grid, kg (ampc_lqg).
  LqgLoopSettings outer;                           ///< Position loop.
  double theta_ref_limit = 0.35;                   ///< |θ_ref| bound, rad.
};

/// Default weights of the LQG loops: the paper's Table 3 input weight and covariances,
/// state weights rescaled for this plant (see studies/paper_study.yaml for why).
LqgStudySettings PaperLqgSettings();
/// Default FBL/LQG settings: FBL gains changed from the paper's Table 5 (which fall on
/// this plant), position loop as lqg_lqg (see studies/paper_study.yaml).
FblStudySettings PaperFblSettings();

/// Default PID/PID settings: the paper's gains (PidCascadeSettings::Paper) balance the
/// full plant but do not settle the position steps within 2 % nor recover from the
/// payload step (the robot runs 12 m off after it); these stiffer gains do (see
/// studies/paper_study.yaml).
PidCascadeSettings StudyPidSettings();

/// Default MPC settings: Table 8 horizons, weights chosen for this plant.
MpcStudySettings PaperMpcSettings();

/// Everything `ampc study` needs to know.
struct StudyConfig {
  Scenario scenario = PaperScenario();
  /// Controllers to run, in order (spec names: pid_pid, lqg_lqg, fbl_lqg, ampc_lqg,
  /// mpc_lqg).
  std::vector<std::string> controllers = {"pid_pid", "lqg_lqg", "fbl_lqg", "ampc_lqg"};
  PidCascadeSettings pid_pid = StudyPidSettings();  ///< Section `pid_pid`.
  LqgStudySettings lqg_lqg = PaperLqgSettings();    ///< Section `lqg_lqg`.
  FblStudySettings fbl_lqg = PaperFblSettings();    ///< Section `fbl_lqg`.
  MpcStudySettings ampc_lqg = PaperMpcSettings();   ///< Section `ampc_lqg`.
  MpcStudySettings mpc_lqg = PaperMpcSettings();    ///< Section `mpc_lqg`.
  std::string source;  ///< The file it was read from ("" for the built-in defaults).
};

/// Reads a study configuration file over the defaults.
/// @throws InputError naming the file, the field and the problem (unknown keys
///         included), for a file that cannot be read or holds bad values.
StudyConfig LoadStudyConfig(const std::filesystem::path& path);

/// The same from YAML text; `origin` names it in error messages.
/// @throws InputError as LoadStudyConfig.
StudyConfig ParseStudyConfig(const std::string& yaml_text, const std::string& origin);

}  // namespace ampc
