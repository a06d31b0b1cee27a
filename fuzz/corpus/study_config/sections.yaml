scenario:
  reference: [[0, 0], [1, 0.5]]
  payload: [[0, 0], [2, 0.1]]
  noise: {seed: 3, sigma_x: 0, sigma_theta: 0}
  torque_limit: 10
mpc_lqg: {prediction_horizon: 20, control_horizon: 5, rho_grid: [0.2, 0.4]}
fbl_lqg: {k: 100, alpha: 20}
plant: {base_mass: 20, link_masses: [1.5, 0.7, 0.4, 0.3]}
