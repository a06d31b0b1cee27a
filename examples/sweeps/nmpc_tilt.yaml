# Recovery from an initial tilt with nmpc_lqg beside the other cascades: initial tilt ×
# payload on the full plant, 10 s from θ₀ (no position step inside the window).
#   ampc sweep --config examples/sweeps/nmpc_tilt.yaml --threads 2 --out nmpc_tilt
# 6 × 3 cells × 6 cascades = 108 runs. nmpc_lqg runs its real-time iteration (one
# Gauss–Newton SQP step per sample), whose moves stay within 2e-3 N·m of the converged
# Ipopt NMPC on the paper scenario (docs/nmpc.md); the payload is on the gripper from
# the start and within the AMPC's default LPV grid (ρ ≤ 0.4 kg).
base:
  scenario:
    duration: 10
    plant: full
  nmpc_lqg: {solver: rti}
controllers: [pid_pid, lqg_lqg, fbl_lqg, ampc_lqg, mpc_lqg, nmpc_lqg]
grid:
  scenario.initial_deg.0: [-10, -20, -25, -30, -35, -40]
  scenario.payload.0.1: [0.0, 0.1, 0.2]
