# The paper study with each controller charged for its own computation, measured: the move
# of each sample reaches the plant after the wall time of that controller step (rounded up
# to the 1 ms integrator step); a step of 10 ms or more is late, its move dropped and the
# previous torque held (a deadline miss). The five cascades of the paper plus nmpc_lqg in
# its default (converged Ipopt) mode. The results depend on the machine and its load.
#   build/release/studies/ampc study paper --config examples/studies/paper_compute_measured.yaml --out paper_compute_measured
simulation: {compute: measured}
controllers: [pid_pid, lqg_lqg, fbl_lqg, ampc_lqg, mpc_lqg, nmpc_lqg]
