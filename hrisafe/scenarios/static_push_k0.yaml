# Static push and release with K = 0: the tool stays where left (thesis 6.1.2).
#
# Thesis section 6.1.2 (K = 0): the person moves the tool along +y and releases it; with no
# virtual stiffness the reference stays where the push left it (thesis Figures 36-37).
task: cartesian
duration: 6.0
trajectory:
  start: [0.447, 0.003, 0.431]   # [m] p_home
  goal: [0.447, 0.003, 0.431]    # [m] hold p_home
  speed: 0.03
  start_time: 0.0
admittance:
  mass: [2.0, 2.0, 2.0]          # [kg]
  damping: [25.0, 25.0, 25.0]    # [N s/m]
  stiffness: [0.0, 0.0, 0.0]     # [N/m] section 6.1.2
push:
  profile: hold_release
  force: [0.0, 5.0, 0.0]         # [N] drifts the reference at F / B = 0.2 m/s
  start: 0.5                     # [s]
  duration: 0.6                  # [s] then released: about 0.12 m from p_home
