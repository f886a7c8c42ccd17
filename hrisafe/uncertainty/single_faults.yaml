# The single faults a design must survive (single-fault tolerance is the design rule).
# Each entry takes one protective measure away, or moves one gain or the loop period to the
# edge of the design's stability margins; `hrisafe verify` runs every entry on the design's
# clamping and collision and fails a design whose body force passes the limit or whose run
# diverges under any of them (unless the design was made with --single-layer).
# Keys: hrisafe/analysis/single_faults.py. Layers: compliance (the admittance yielding to the
# estimated force), stop (the force stop), force_cap (the cap on the PD's Cartesian force),
# speed (the speed supervision: the stop also latches when the tool tip's speed from the joint
# encoders passes safety.max_tool_speed; it acts through the same safe hold, so a failed stop
# takes it too).
name: single_faults
description: >-
  One failed protective measure at a time (the stop disabled; the force estimate stuck at zero
  or frozen; joint 1's torque signal lost; 20 missed control cycles at the contact; the PD's
  force cap removed; the speed supervision removed), and the stability margins of the design's admittance (stiffness x2,
  damping x0.5, mass x0.5, a 2 ms control period).
faults:
  - name: stop_disabled
    description: the force stop never acts (a failed stop channel)
    set: {safety.stop: false}
    disables: [stop, speed]
  - name: estimate_zero
    description: the force estimate reads zero from the start of the run
    set: {faults.estimate: zero}
    disables: [compliance, stop]
  - name: estimate_frozen
    description: the force estimate is frozen at its value when the run starts
    set: {faults.estimate: frozen}
    disables: [compliance, stop]
  # Joint 1 matters most at the task's pose: its axis is vertical, so it carries no gravity
  # torque and a lost reading trips no false stop (joints 2 and 4, which hold the arm up, read
  # their whole gravity torque as contact and stop at once), while the -y contact force at the
  # tool, 0.45 m from that axis, loads it more than any other joint: without it the estimate
  # loses most of the contact (measured with the thesis's gains in clamping: 65.7 N against
  # 12.5 N intact, the stop late at 4.5 s).
  - name: lost_joint_1
    description: joint 1's measured torque reads zero from the start of the run
    set: {faults.lost_joint: 1}
    disables: [compliance, stop]
  - name: missed_cycles_20
    description: 20 consecutive control cycles (20 ms) missed from the contact, the torque held
    set: {faults.missed_cycles: 20}
    start: contact
    disables: [compliance, stop]
  - name: force_cap_disabled
    description: the cap on the PD's Cartesian force removed (a failed cap)
    set: {cartesian_pd.force_cap: null}
    disables: [force_cap]
  - name: speed_supervision_disabled
    description: the speed supervision removed (a failed encoder channel; the force stop stays)
    set: {safety.max_tool_speed: null}
    disables: [speed]
  - name: stiffness_x2
    description: the admittance stiffness K twice the design's (a stability margin)
    scale: {admittance.stiffness: 2.0}
    disables: []
  - name: damping_half
    description: the admittance damping B half the design's (a stability margin)
    scale: {admittance.damping: 0.5}
    disables: []
  - name: mass_half
    description: the admittance mass M half the design's (a stability margin)
    scale: {admittance.mass: 0.5}
    disables: []
  - name: period_2ms
    description: the control loop at 2 ms (500 Hz, as Kortex API clients report) instead of 1 ms
    set: {controller.period: 0.002}
    disables: []
