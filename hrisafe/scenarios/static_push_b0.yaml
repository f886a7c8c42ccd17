# Static push and release with B = 0: the reference oscillates (thesis 6.1.1).
#
# Thesis section 6.1.1 (B = 0): the person moves the tool along +y and releases it; with no
# virtual damping the admittance reference oscillates after the release (thesis Figure 35).
# K = 150 N/m, M = 2 kg: the reference swings undamped at sqrt(K / M) = 8.66 rad/s (1.4 Hz);
# released after half a period it keeps oscillating with amplitude 2 F / K = 6.7 cm.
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
  force: [0.0, 5.0, 0.0]         # [N]
  start: 0.5                     # [s]
  duration: 0.363                # [s] half a period pi sqrt(M / K): released at the far end
