# The fair study on the planar quadrotor: LQG, linear MPC, AMPC scheduled on the payload
# and NMPC (RTI), each autotuned with the same budget per parameter against the same
# cost, then evaluated over noise seeds the tuning never saw, on the tuning scenario and
# on a held-out one (other steps, another payload). A CI-sized run:
#   ampc study fair --config examples/studies/quadrotor_fair.yaml --budget-per-parameter 6 \
#     --restarts 1 --seeds 2..3 --held-out-seeds 101,102 --no-figures --out fair_small
# The full run (docs/tuning-and-sweeps.md, "Any plant"):
#   ampc study fair --config examples/studies/quadrotor_fair.yaml --threads 2 --out fair_quad
plant: {model: planar_quadrotor}
controllers: [lqg, mpc, ampc, nmpc]
ampc: {schedule: payload, grid: [0, 0.1, 0.2, 0.3], grid_absolute: true}
scenario:
  duration: 8
  ts: 0.02
  references: {x: [[0, 0], [1, 1]], y: [[0, 0], [3, 0.5]]}
  events: [[5, payload, 0.2]]          # a payload of 0.2 kg picked up in flight
  noise: {x: 0.002, y: 0.002}         # phi noise-free: its IAE counts in rad·s
tuning:
  budget_per_parameter: 10
  restarts: 2
  seeds: [1]
  evaluation_seeds: [2, 3, 4, 5, 6]
  w_u: 0.01
held_out:
  references: {x: [[0, 0], [1, -0.5], [4, 0.5]], y: [[0, 0], [2, -0.3]]}
  events: [[3, payload, 0.1], [6, payload, 0.25]]
  seeds: [101, 102, 103, 104, 105]
