# Plant parameters of the two-wheeled robot manipulator (docs/plant.md, "Parameters"); these
# are the built-in defaults, for `ampc simulate --params` and `ampc linearize --params`.
# Every key is optional; an unknown key is an error. SI units, set points in degrees.
base_mass: 18           # M, kg (wheels, axle, chassis)
wheel_inertia: 0.0225   # J_w, kg m^2 (both wheels)
wheel_radius: 0.15      # R, m
track_width: 0.65       # W, m (unused by the planar model)
gravity: 9.81           # m/s^2
friction_x: 0           # b_x, N s/m
friction_theta0: 0      # b_0, N m s/rad
torque_limit: 15        # tau_max, N m (both wheels)
payload: 0              # m_p, kg, at the tip of the last link
link_masses: [1.5, 0.7, 0.4, 0.2]    # m_0..m_3, kg (link 0 passive)
link_lengths: [0.2, 0.2, 0.2, 0.1]   # l_0..l_3, m
servo_kp: [140, 30, 2]               # N m/rad, joints 1..3
servo_kd: [7, 1.5, 0.1]              # N m s/rad
arm_setpoint_deg: [10, 10, 10]       # posture set points of theta_1..theta_3
