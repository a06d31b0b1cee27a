base_mass: 10
link_masses: [1.0, 0.5]
link_lengths: [0.3, 0.2]
servo_kp: [50]
servo_kd: [2]
arm_setpoint_deg: [0]
payload: 0.1
