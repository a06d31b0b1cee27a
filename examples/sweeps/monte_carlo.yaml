# Robustness to plant-parameter uncertainty: the paper scenario (200 s, full plant, the
# 0.2 kg payload at 100 s) for 100 draws of ±10 % uniform uncertainty on every mass and
# length of the robot, each draw with its own sensor-noise seed.
#   ampc sweep --config examples/sweeps/monte_carlo.yaml --threads 2 --out mc
# The controllers are designed on the nominal robot; each draw's robot is the one
# simulated. summary.json: per cascade the mean, 95 % CI and fall rate.
#
# Two settings differ from the paper study, both because of the uncertainty:
# - the plant is integrated with RK4 at 0.5 ms instead of 1 ms: with 10 % shorter arm
#   links the servoed arm is stiffer and RK4 at 1 ms goes numerically unstable (the
#   robot then "drives away" under zero torque); at 0.5 ms the worst corners of the box
#   agree with 0.25 ms to 1e-9 m;
# - the AMPC holds its model at the edge of its LPV grid (outside_grid: clamp): the told
#   ρ = m_last + payload moves with the drawn link mass, outside [0.2, 0.4] kg in most
#   draws, and the default policy (error) would refuse to run.
base:
  simulation: {dt: 0.0005}
  ampc_lqg: {outside_grid: clamp}
controllers: [pid_pid, lqg_lqg, fbl_lqg, ampc_lqg, mpc_lqg]
monte_carlo:
  draws: 100
  seed: 1
  noise_seeds: true
  plant: {base_mass: 0.10, link_masses: 0.10, link_lengths: 0.10, wheel_radius: 0.10}
