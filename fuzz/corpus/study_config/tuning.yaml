tuning:
  plant: rigid
  budget: 20
  global: crs2
  local: sbplx
  global_share: 0.4
  seeds: [1, 2]
  payloads: [[[0, 0]], [[0, 0], [2, 0.3]]]
  robust: worst
  w_theta: 5
  w_u: 0.02
  fall_penalty: 500
  seed: 7
controllers: [lqg_lqg]
lqg_lqg:
  inner: {q: [100, 1], qi: 1000, r: 1.0e-5}
