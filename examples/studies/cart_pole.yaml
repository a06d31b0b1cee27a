# `ampc study run` on the cart-pole of the plant table (`ampc plants` lists its names):
# LQG and linear MPC on two cart position steps, the pole starting tilted and a mass
# added at the pole's tip mid-run, over three noise seeds.
#   build/release/studies/ampc study run --config examples/studies/cart_pole.yaml --out out/cart_pole
plant: {model: cart_pole, mass_pole: 0.1, half_length: 0.5}
controllers: [lqg, mpc]
scenario:
  duration: 12
  ts: 0.02
  references:
    x: [[0, 0], [1, 0.5], [7, 0]]
  events: [[4, payload, 0.05]]
  noise: {x: 0.001, theta: 0.002}
  initial: {theta: 0.05}
  integration: {dt: 0.002}
seeds: [1, 2, 3]
