# Static push and release with B = 0: the reference oscillates (thesis 6.1.1).
#
# Thesis section 6.1.1 (B = 0): the person moves the tool along +y and releases it; with no
# virtual damping the admittance reference oscillates after the release (thesis Figure 35).
# K = 150 N/m, M = 2 kg: an undamped 1.4 Hz oscillation of the reference.
task: cartesian
duration: 6.0
trajectory:
  start: [0.447, 0.003, 0.431]   # [m] p_home
  goal: [0.447, 0.003, 0.431]    # [m] hold p_home
  speed: 0.03
  start_time: 0.0
admittance:
  mass: [2.0, 2.0, 2.0]          # [kg]
  damping: [0.0, 0.0, 0.0]       # [N s/m] section 6.1.1
  stiffness: [150.0, 150.0, 150.0]  # [N/m]
push:
  profile: hold_release
  force: [0.0, 10.0, 0.0]        # [N]
  start: 0.5                     # [s]
  duration: 1.5                  # [s] then released
