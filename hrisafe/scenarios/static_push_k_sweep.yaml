# Held static push, B = 250, one K of the thesis's K sweep (thesis 6.1.3).
#
# Thesis section 6.1.3 (constant B, K varied): B = 250 N s/m (Kinova's recommendation quoted in
# the thesis) and a held push along +y; the reference settles at F / K. One point (K = 300 N/m);
# sweep K as the thesis did (50 .. 3000 N/m, Table 8) with
#   hrisafe sweep static_push_k_sweep --grid admittance.stiffness=50,300,750,3000
task: cartesian
duration: 8.0
trajectory:
  start: [0.447, 0.003, 0.431]   # [m] p_home
  goal: [0.447, 0.003, 0.431]    # [m] hold p_home
  speed: 0.03
  start_time: 0.0
admittance:
  mass: [2.0, 2.0, 2.0]          # [kg]
  damping: [250.0, 250.0, 250.0] # [N s/m] section 6.1.3
  stiffness: [300.0, 300.0, 300.0]  # [N/m]
push:
  profile: constant
  force: [0.0, 10.0, 0.0]        # [N]
  start: 0.5                     # [s]
  duration: 1.0                  # [s] (unused by a constant push)
