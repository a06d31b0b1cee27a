tuning:
  plant: rigid
  budget: 20
? global: c1, 2]
  payloads: [[[0, 0]], [[0, 0], [2, 0.3]]]
  robust: worst
  w_theta: 5
  w_u: 0.02
  fall_penalty: 500
  seed: 7
contr/lners: [lqg_lqg]
lqg_lqg:
  inner: {q: [100, 1], qi: 1000, r: 1.0e-5}
