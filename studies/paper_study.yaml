# The configuration of the paper study (`ampc study paper --config studies/paper_study.yaml`).
# Running without --config uses exactly these values (they are the built-in defaults, and a
# test compares the whole parsed file with them), so this file documents what the study runs
# and is the starting point for variations. `ampc study paper` writes the whole
# configuration it ran, every field of every section, to DIR/config.yaml.
#
# Units: SI throughout, angles in rad (scenario.initial_deg in degrees), torque in N·m.
# Every controller is designed on the virtual inverted pendulum of the plant at its arm
# posture and nominal payload (m_cog = 2.8 kg, l_cog = 0.24431 m, M_e = 19 kg) and runs
# against the full 5-DOF plant. It sees only the noisy x and θ_cog (and ρ for ampc_lqg).
#
# Where the sections below depart from the paper (the "CARRIES OVER ONLY IN PART" and
# "DOES NOT CARRY OVER" notes), report.md opens with a table of every departure, the
# paper's value and what a run with it does, measured anew each time; `ampc study paper
# --settings paper` runs the paper's own values instead.

scenario:                      # docs/paper-study.md, "Scenario `paper`"
  duration: 200                # s
  ts: 0.01                     # control sample time, s
  plant: full                  # full | rigid
  initial_deg: [-10, 10, 10, 10]
  reference: [[0, 0], [10, 1], [50, 0], [120, 1], [160, 0]]   # [t s, x_ref m], held
  payload: [[0, 0], [100, 0.2]]                               # [t s, kg], held
  noise: {seed: 1, sigma_x: 1.0e-4, sigma_theta: 1.0e-3}
  torque_limit: 15             # N·m

# Metrics (metrics.json; the report states them too): IAE = Σ|e|·Ts, ISE = Σe²·Ts,
# MAE = mean |e| for e_x = x_ref − x (m) and e_θ = θ_ref − θ_cog (rad); ISCI = Σu²·Ts.
# Departures from the paper's study: every payload change is scored by the peak |e_x| and
# the IAE of e_x and e_θ over 20 s after it, cut at the next event (reference or payload
# change) — payload_response, payload_iae_x, payload_peak_x; the recovery time (|e_x| ≤
# 2 cm and |e_θ| ≤ 1° to the window's end) is only a secondary figure, a threshold that a
# run just inside the bands passes at once. A settling time is measured from its step to
# the next event of any kind. peak_theta includes the initial tilt; peak_theta_after_start
# is from the first event on.

# How the report judges a claim "A below B" (docs/paper-study.md, "Claims"): on the paired
# difference A − B (over `--seeds`: its mean and intervals; one run: the point) against a
# margin of practical equivalence, a share of B's mean: *holds* / *fails* when the 95 %
# interval lies wholly beyond −margin / +margin, *equivalent* when the 90 % interval lies
# inside ±margin (two one-sided tests at 5 %), *inconclusive* otherwise; *not comparable*
# when a run fell or failed. 5 % for the linear errors (IAE); 10 % for the quadratic ones
# (ISE, ISCI: 10 % of a square is about 5 % of its root). The paper's smallest ranked gap
# is 13 % (ISE x, LQG/LQG against FBL/LQG, Tables 4 and 7); these stay well below it.
claims:
  margins: {iae_x: 0.05, ise_x: 0.1, payload_iae_x: 0.05, isci: 0.1}

# Also registered, not in the paper's list: ampc_est_lqg (ampc_lqg scheduled on its own
# estimate of rho instead of the told value; `--controllers ...,ampc_est_lqg`).
controllers: [pid_pid, lqg_lqg, fbl_lqg, ampc_lqg, mpc_lqg]

# How the plant is integrated between control samples (zero-order hold): rk4 at the fixed
# step dt, or rk45 (adaptive Dormand–Prince, steps <= dt, relative tolerance rtol). RK4 at
# 1 ms is accurate for this robot but near its stability limit: an arm with 10 % shorter
# links needs dt = 0.5 ms (examples/sweeps/monte_carlo.yaml).
simulation:
  integrator: rk4
  dt: 0.001
  rtol: 1.0e-9

# What `ampc study paper --seeds` draws besides the sensor noise (docs/paper-study.md,
# "Over seeds"). plant: a relative uniform spread per plant parameter, the keys of a
# sweep's monte_carlo.plant (e.g. {link_masses: 0.1, link_lengths: 0.1}); seed s then
# also draws the plant from s, the same plant for every controller of the seed, the
# controllers still designed on the nominal plant above. {}: the nominal plant on every
# seed (sensor noise only).
uncertainty:
  plant: {}

# How `ampc autotune` and `ampc study fair` search: the same for every cascade. The search
# space is each controller's registered parameters (every field below that has search
# bounds: gains and weights over decades around the hand-tuned value, on a log scale;
# horizons as integers), in unit coordinates. The cost of a candidate is
#   J = IAE_x + w_theta·IAE_θ + w_u·ISCI
# over the scenario on `plant`, plus fall_penalty·(2 − t_fall/T) if it falls (a slope
# for the optimizer: the earlier, the worse), or 3·fall_penalty if its design fails;
# `robust` combines the noise `seeds`. A global stage (direct_l, crs2, esch, isres or
# none) takes global_share of the budget from the hand-tuned point's box, then a local
# derivative-free polish (bobyqa, sbplx, neldermead or none) from the best point so far.
tuning:
  plant: rigid                 # tuned on the rigid plant (faster); evaluated on the full one
  budget_per_parameter: 40     # evaluations per tuned parameter and restart (PID 6 → 240,
                               # AMPC 16 → 640): the same effort per dimension; 0: `budget`
  budget: 500                  # evaluations per controller and restart when budget_per_parameter is 0
  global: direct_l             # deterministic: no random numbers
  local: bobyqa
  global_share: 0.5
  seeds: [1]
  payloads: []                 # payload schedules to tune over too ([] : the scenario's)
  robust: mean                 # mean | worst over seeds × payloads
  w_theta: 10                  # m per rad
  w_u: 0.01                    # per N²·m²·s
  fall_penalty: 1000
  seed: 1                      # for the stochastic global algorithms (crs2, esch, isres)
  restarts: 2                  # independent searches per controller (k >= 1: without the
                               # hand-tuned point, the global stage randomized, seed + k)
  restart_margin: 0.02         # restarts' tuned costs further apart than 2 %: "not converged"
  bound_tolerance: 0.01        # within 1 % of the box of a bound: reported "at bound"
  widen: 1                     # > 1: study fair re-tunes at-bound parameters in a box widened so
  evaluation_seeds: [2, 3, 4, 5, 6]  # study fair's evaluation seeds (disjoint from seeds)

# The held-out scenario of `ampc study fair`. Every field of `scenario:` may be given here;
# those not given are derived from the scenario above (docs/tuning-and-sweeps.md): duration
# 0.75·T, references 0, −A/2 at T/40, 1.5·A at 0.225·T, 0 at 0.55·T (A the largest |x_ref|),
# payload 0.75·P at 0.4·T and 0.25·P at 0.475·T (P the largest payload), the first initial
# angle × 1.5; ts, plant, noise and torque limit as the scenario's. Here: 150 s, references
# [[0, 0], [5, -0.5], [45, 1.5], [110, 0]], payload [[0, 0], [80, 0.15], [95, 0.05]],
# initial_deg [-15, 10, 10, 10].
held_out:
  seeds: [101, 102, 103, 104, 105]   # evaluation noise seeds (disjoint from tuning.seeds)

# PID/PID (paper §IV): inner loop in rad and N·m, the outer loop's output read in degrees
# (θ_ref = π/180 · PID_x output), as docs/paper-study.md notes. Derivative filters
# (0.01 s) and back-calculation anti-windup are the toolkit's; the paper states neither.
# CARRIES OVER ONLY IN PART: the paper's gains (inner Kp = −77.306, Ki = −8.721,
# Kd = −28.862; outer Kp = 0.426, Ki = 0.02, Kd = 1.319) balance the full plant through
# the scenario, but settle only the first position step (30.6 s) and after the payload
# step the robot runs 11.4 m off before it returns (IAE x = 209). The gains below are
# stiffer so that every step settles and the payload step is recovered; to run the
# paper's, put its values here.
pid_pid:
  inner: {kp: -200, ki: -300, kd: -20, derivative_filter_s: 0.01}
  outer: {kp: 3, ki: 0.3, kd: 6, derivative_filter_s: 0.01}
  outer_output_scale: 0.017453292519943295   # rad per outer-output unit (π/180)
  theta_ref_limit: 0.35                      # |θ_ref| bound, rad

# LQG/LQG (paper §V, Table 3). Inner: LQI on the lean model (θ, θ̇) with the integral of
# θ_ref − θ; outer: LQI on ẍ = g θ_ref with the integral of x_ref − x; each with a
# steady-state Kalman filter (G = I). DOES NOT CARRY OVER: the paper's state weights
# (inner Q = 0.01, Qi = 0.8; outer Q = 0.1, Qi = 0.8, R = 0.1) give on this plant an
# inner loop (slowest pole −0.3 rad/s) slower than the outer one, and the robot falls at
# t = 4.5 s. Kept from the paper: the inner R = 1e-5 and the covariances Qn, Rn. Changed:
# the state weights, so that the inner poles are about −530, −10, −1.8 rad/s and the
# outer ones −0.28 ± 0.17j, −0.93 rad/s (a slow outer loop around a fast inner one).
lqg_lqg:
  inner: {q: [1000, 10], qi: 3000, r: 1.0e-5, qn: [1, 1], rn: 1}
  outer: {q: [0.1, 1], qi: 0.01, r: 100, qn: [0.1, 0.1], rn: 1}
  theta_ref_limit: 0.35

# FBL/LQG (paper §VI, Tables 5–6). The linearizing law is derived from the pendulum of
# docs/plant.md (the paper's eq. 11 has the wrong sign of u: "Inputs and forces"). DOES NOT
# CARRY OVER: k = 10, α = 0.1 (error damping ratio 0.016) fall at t ≈ 6 s on this plant;
# used instead: a critically damped error at 10 rad/s (k = 100, α = 20). θ̇ comes from a
# Kalman filter on the linear lean model with the sensor's variance rn = σ_θ². The
# position loop is that of lqg_lqg (the paper's Table 6 weights alone fall too, at 3.0 s).
fbl_lqg:
  k: 100
  alpha: 20
  qn: [1, 100]
  rn: 1.0e-6
  outer: {q: [0.1, 1], qi: 0.01, r: 100, qn: [0.1, 0.1], rn: 1}
  theta_ref_limit: 0.35

# AMPC/LQG (paper §VII, Table 8): p = 10, m = 2, 4 states, inputs [τ, d] with d an
# unmeasured input disturbance (integrated white noise, offset-free), 1 output θ_cog; the
# LPV model of the pendulum at ρ ∈ {0.2, 0.3, 0.4} kg interpolated at every sample with
# the measured ρ; a time-varying Kalman filter (eq. 26) on the current local model. The
# paper gives no weights: w_y, w_Δu and the covariances are the toolkit's (MATLAB's
# defaults w_y = 1, w_Δu = 0.1 in rad and N·m let the robot fall at t ≈ 1 s; w_y = 100
# balances it; w_y ≥ 1000 chatters on the sensor noise, ISCI × 20).
ampc_lqg:
  prediction_horizon: 10
  control_horizon: 2
  output_weight: 100
  input_weight: 0.0
  input_rate_weight: 0.1
  theta_bound: 0.5             # soft output bound |θ| ≤ 0.5 rad (eq. 24) with one slack per stage
  slack_weight: 1.0e+5         # ρ_ε
  state_noise: 1.0e-4
  disturbance_noise: 1.0e-2
  measurement_noise: 1.0e-6
  backend: active_set          # any QP backend id (ampc solvers)
  formulation: condensed       # condensed | sparse
  qp_tolerance: 1.0e-9         # absolute QP tolerance (moves agree across backends to 1e-6 N·m)
  rho_grid: [0.2, 0.3, 0.4]
  outside_grid: error          # a ρ outside rho_grid stops the run (clamp: nearest end point, counted)
  discretization: interpolate  # the grid's discrete models interpolated at ρ(k) | exact: the
                               # interpolated continuous model ZOH-discretized every sample.
                               # Identical here (ρ is always a grid point); with off-grid
                               # payloads the torque differs by < 2e-6 N·m, the metrics by
                               # < 2e-7 relative (docs/performance.md)
  outer: {q: [0.1, 1], qi: 0.01, r: 100, qn: [0.1, 0.1], rn: 1}
  theta_ref_limit: 0.35

# MPC/LQG: the same controller on the single local model at the nominal ρ = 0.2 kg,
# not adapted (what adaptation buys).
mpc_lqg:
  prediction_horizon: 10
  control_horizon: 2
  output_weight: 100
  input_weight: 0.0
  input_rate_weight: 0.1
  theta_bound: 0.5
  slack_weight: 1.0e+5
  state_noise: 1.0e-4
  disturbance_noise: 1.0e-2
  measurement_noise: 1.0e-6
  backend: active_set
  formulation: condensed
  qp_tolerance: 1.0e-9
  outer: {q: [0.1, 1], qi: 0.01, r: 100, qn: [0.1, 0.1], rn: 1}
  theta_ref_limit: 0.35
