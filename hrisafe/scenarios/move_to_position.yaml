# p_home -> p_desired along -y at 3 cm/s, orientation held (thesis 6.2).
#
# Thesis section 6.2 "Move to Position": the tool flange moves from p_home to p_desired along -y
# at 3 cm/s with its orientation held (start configuration: inverse kinematics near the Kortex
# Home pose). Admittance: the final design of section 6.2.3 (M = 2 kg, B = 25 N s/m,
# K = 150 N/m); Cartesian PD: kp 1800 N/m, 200 N m/rad (section 6). The 35 N stop is armed.
# The line lasts 0.254 m / 0.03 m/s = 8.47 s after a 0.5 s hold; 3 s more to settle.
task: cartesian
duration: 12.0
trajectory:
  start: [0.447, 0.003, 0.431]   # [m] p_home
  goal: [0.447, -0.251, 0.431]   # [m] p_desired
  speed: 0.03                    # [m/s]
  start_time: 0.5                # [s]
admittance:
  mass: [2.0, 2.0, 2.0]          # [kg] thesis Table 7
  damping: [25.0, 25.0, 25.0]    # [N s/m] section 6.2.3
  stiffness: [150.0, 150.0, 150.0]  # [N/m] section 6.2.3
  law: thesis
safety:
  stop_threshold: 35.0           # [N] section 6.2.2
  stop: true
