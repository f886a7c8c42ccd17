# Move to position; a hand is pinned between the forearm and a wall (thesis 7.1).
#
# move_to_position (thesis 6.2); the person's hand (ISO/TS 15066 hand_fingers: quasi-static
# 140 N, k 75 N/mm, m_H 0.6 kg) rests against a wall 2 cm ahead of the forearm link near the elbow,
# across the path that point sweeps during the move; the forearm's collision capsule presses it
# through the same compliant contact as the tool tip would. The 35 N tool-force stop is armed:
# it acts on the estimator's tool force, which reads a link contact wrongly (contact isolation
# and the link reactions are the `reaction` section).
task: cartesian
duration: 10.0
trajectory:
  start: [0.447, 0.003, 0.431]   # [m] p_home
  goal: [0.447, -0.251, 0.431]   # [m] p_desired
  speed: 0.03                    # [m/s]
  start_time: 0.5                # [s]
human:
  mode: clamping
  region: hand_fingers
  table: iso_ts_15066
  link: forearm_link
  link_point: [0.0, -0.05, 0.0]  # [m] forearm frame: near the elbow (the link is 0.21 m long)
  link_gap: 0.02                 # [m] forearm surface to the hand at the start
safety:
  stop_threshold: 35.0           # [N] thesis section 6.2.2
  stop: true
