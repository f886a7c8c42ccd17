# Robot holds p_home, a person pushes the tool along +y: impulse (thesis 6.1).
#
# Thesis section 6.1 "Static interaction": the robot holds p_home while a person pushes the tool
# along +y. Default: a short push (half-sine impulse, 10 N peak, 0.2 s) with the section 6.2.3
# admittance (M = 2 kg, B = 25 N s/m, K = 150 N/m). For a held push use
# --set push.profile=constant; the variants static_push_b0, static_push_k0 and
# static_push_k_sweep reproduce 6.1.1, 6.1.2 and 6.1.3.
task: cartesian
duration: 4.0
trajectory:
  start: [0.447, 0.003, 0.431]   # [m] p_home
  goal: [0.447, 0.003, 0.431]    # [m] hold p_home
  speed: 0.03
  start_time: 0.0
push:
  profile: impulse
  force: [0.0, 10.0, 0.0]        # [N] towards +y
  start: 0.5                     # [s]
  duration: 0.2                  # [s] pulse width
