# The paper study with each controller charged for its own computation by a stated time
# per step, so that the results are the same on any machine: the move of each sample
# reaches the plant after that time rounded up to the 1 ms integrator step; a time of
# 10 ms or more is late, its move dropped and the previous torque held (a deadline
# miss). The five cascades of the paper plus nmpc_lqg in its default (converged Ipopt)
# mode. The times are p99s of the controllers' step wall time measured on the project's
# 2-core VM: the linear cascades from timing.json of `ampc study paper` (compute: none),
# nmpc_lqg from bench_nmpc (ipopt, N = 20: median 3.6 ms, p99 5.1 ms); bench/RESULTS.md
# ("Computation charged in the closed loop") keeps the runs.
#   build/release/studies/ampc study paper --config examples/studies/paper_compute_model.yaml --out paper_compute_model
simulation:
  compute: model
  compute_time:
    pid_pid: 6.0e-8
    lqg_lqg: 2.4e-7
    fbl_lqg: 2.6e-7
    ampc_lqg: 3.8e-6
    mpc_lqg: 4.3e-6
    nmpc_lqg: 5.1e-3
controllers: [pid_pid, lqg_lqg, fbl_lqg, ampc_lqg, mpc_lqg, nmpc_lqg]
