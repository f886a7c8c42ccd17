# Gains that follow the body region (thesis section 7.2): hand, then forearm, then chest.
#
# move_to_position (thesis 6.2: p_home -> p_desired along -y at 3 cm/s). During the move the
# person's hand is nearest the tool (0-3 s), then the forearm (3-6 s), then the chest (from 6 s),
# which the tool meets at y = -0.20 m (about 7.3 s; a free body, ISO/TS 15066 Annex A's
# transient contact). A simulated camera (30 frames/s, 0.1 s latency, 5 % of frames naming a
# wrong region, 2 % lost) names the nearest region; three agreeing frames make it certain, and
# while it is uncertain or stale (no frame for 0.2 s) the fallback region's gains serve.
# The schedule below is `hrisafe optimize --schedule --regions hand_fingers,lower_arm_wrist,chest
# --table iso_ts_15066` (3 cm/s): the hand gets a softer filter (K 6.27e5 N/m) than the forearm
# and chest (K 2.13e6 N/m, stiff at damping ratio 0.7), stop thresholds from each
# region's quasi-static limit (140, 160, 140 N), fallback hand_fingers (its gains keep every
# region's limits). No common Lyapunov function exists for the three, so each gain set is kept at
# least the certificate's dwell time, 2 ticks. Run another design with --config DIR/schedule.yaml.
task: cartesian
duration: 12.0
trajectory:
  start: [0.447, 0.003, 0.431]   # [m] p_home
  goal: [0.447, -0.251, 0.431]   # [m] p_desired
  speed: 0.03                    # [m/s]
  start_time: 0.5                # [s]
human:
  mode: collision
  region: chest
  table: iso_ts_15066
  position: [0.447, -0.20, 0.431]  # [m] the chest's surface, on the path
safety:
  stop_threshold: 137.45         # [N] the chest's scheduled threshold (the region touched)
  stop: true
perception:
  enabled: true
  nearest:
    - {start: 0.0, region: hand_fingers}
    - {start: 3.0, region: lower_arm_wrist}
    - {start: 6.0, region: chest}
  frame_rate: 30.0               # [Hz]
  latency: 0.1                   # [s]
  misclassification_rate: 0.05   # [-]
  drop_rate: 0.02                # [-]
  vote_frames: 3
  stale_timeout: 0.2             # [s]
schedule:
  fallback: hand_fingers
  min_switch_interval_s: 0.002   # [s] the switching certificate's dwell time (2 ticks)
  regions:
    chest:
      action: own_gains
      admittance:
        damping: [2886.9376252623188, 2886.9376252623188, 2886.9376252623188]
        law: thesis
        mass: [2.0, 2.0, 2.0]
        stiffness: [2126124.767336648, 2126124.767336648, 2126124.767336648]
      stop_threshold: 137.45185470893995
    hand_fingers:
      action: own_gains
      admittance:
        damping: [1567.2394055917082, 1567.2394055917082, 1567.2394055917082]
        law: thesis
        mass: [2.0, 2.0, 2.0]
        stiffness: [626591.6898206, 626591.6898206, 626591.6898206]
      stop_threshold: 134.47292133780314
    lower_arm_wrist:
      action: own_gains
      admittance:
        damping: [2886.9376252623188, 2886.9376252623188, 2886.9376252623188]
        law: thesis
        mass: [2.0, 2.0, 2.0]
        stiffness: [2126124.767336648, 2126124.767336648, 2126124.767336648]
      stop_threshold: 157.42335206429044
  speed: 0.03
  table: iso_ts_15066
