# The recovery from an initial tilt (examples/sweeps/nmpc_tilt.yaml) with each controller
# charged for its computation by a stated time per step (simulation: {compute: model}):
# nmpc_lqg in its RTI mode at its p99 of bench_nmpc (rti, N = 20: 456 µs, one 1 ms
# integrator step of delay) and at a loaded machine's p99 (4.85 ms, 5 steps; the
# `compute_time.nmpc_lqg` axis), the linear cascades at the p99s of
# examples/studies/paper_compute_model.yaml.
#   ampc sweep --config examples/sweeps/nmpc_tilt_compute.yaml --threads 2 --out nmpc_tilt_compute
# 2 × 3 × 2 cells × 6 cascades = 72 runs.
base:
  scenario:
    duration: 10
    plant: full
  nmpc_lqg: {solver: rti}
  simulation:
    compute: model
    compute_time:
      pid_pid: 6.0e-8
      lqg_lqg: 2.4e-7
      fbl_lqg: 2.6e-7
      ampc_lqg: 3.8e-6
      mpc_lqg: 4.3e-6
      nmpc_lqg: 4.56e-4
controllers: [pid_pid, lqg_lqg, fbl_lqg, ampc_lqg, mpc_lqg, nmpc_lqg]
grid:
  scenario.initial_deg.0: [-25, -30]
  scenario.payload.0.1: [0.0, 0.1, 0.2]
  simulation.compute_time.nmpc_lqg: [4.56e-4, 4.85e-3]
