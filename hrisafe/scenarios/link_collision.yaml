# Move to position; the forearm sweeps into a person's free upper arm (thesis 7.1).
#
# move_to_position (thesis 6.2); the person's upper arm (ISO/TS 15066 upper_arm_elbow: transient
# 300 N, k 30 N/mm, m_H 3 kg) stands free 2 cm ahead of the forearm link towards the wrist, across
# the path that point sweeps during the move (transient contact, Annex A two-body model). The
# 35 N tool-force stop is armed (it acts on the estimator's tool force).
task: cartesian
duration: 10.0
trajectory:
  start: [0.447, 0.003, 0.431]   # [m] p_home
  goal: [0.447, -0.251, 0.431]   # [m] p_desired
  speed: 0.03                    # [m/s]
  start_time: 0.5                # [s]
human:
  mode: collision
  region: upper_arm_elbow
  table: iso_ts_15066
  link: forearm_link
  link_point: [0.0, -0.15, 0.0]  # [m] forearm frame: towards the wrist
  link_gap: 0.02                 # [m] forearm surface to the upper arm at the start
safety:
  stop_threshold: 35.0           # [N] thesis section 6.2.2
  stop: true
