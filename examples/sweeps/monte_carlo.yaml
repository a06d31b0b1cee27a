# Robustness to plant-parameter uncertainty: the paper scenario (200 s, full plant, the
# 0.2 kg payload at 100 s) for 100 draws of ±10 % uniform uncertainty on every mass and
# length of the robot, each draw with its own sensor-noise seed.
#   ampc sweep --config examples/sweeps/monte_carlo.yaml --threads 2 --out mc
# The controllers are designed on the nominal robot; each draw's robot is the one
# simulated. summary.json: per cascade the mean, 95 % CI and fall rate.
controllers: [pid_pid, lqg_lqg, fbl_lqg, ampc_lqg, mpc_lqg]
monte_carlo:
  draws: 100
  seed: 1
  noise_seeds: true
  plant: {base_mass: 0.10, link_masses: 0.10, link_lengths: 0.10, wheel_radius: 0.10}
