# Where each cascade survives: payload mass × initial tilt on the full plant.
#   ampc sweep --config examples/sweeps/fall_map.yaml --threads 2 --out fall_map
# 11 × 8 cells × 5 cascades = 440 runs of 30 s. The payload is on the gripper from the
# start (the schedule's only point, at t = 0); the robot starts tilted by θ₀ and has a
# 1 m position step at 10 s. The AMPC's LPV grid is widened to cover ρ = 0.2 … 1.2 kg;
# every cascade is designed at the nominal (empty-gripper) plant, as in the paper study.
base:
  scenario:
    duration: 30
    plant: full
    reference: [[0, 0], [10, 1]]
    payload: [[0, 0]]
  ampc_lqg: {rho_grid: [0.2, 0.4, 0.6, 0.8, 1.0, 1.2]}
controllers: [pid_pid, lqg_lqg, fbl_lqg, ampc_lqg, mpc_lqg]
grid:
  scenario.initial_deg.0: [-5, -10, -15, -20, -25, -30, -35, -40]
  scenario.payload.0.1: [0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
