# A realistic Kinova Gen3 and person: what the arm, its sensors and the person may really be,
# around the nominal model the controllers and the estimator use. Every value names its source
# or says ASSUMPTION and why. Units are those of the scenario keys (hrisafe/config.py).
name: gen3_realistic
description: >-
  Kinova Gen3 with joint torque sensing: latency of 0-2 samples beyond the loop's own one,
  torque noise up to 0.1 N m std and bias up to 0.2 N m per joint, an unknown payload up to
  0.5 kg, unmodelled Coulomb friction up to 0.5 N m per joint, reflected rotor inertia off by
  up to 30 %, the person's region stiffness and effective mass within +-25 % of the table,
  the body's face up to 15 degrees off square to the path, a clamped region resting up to
  2 cm in front of its support, a torque-sensor gain off by up to 2 % per joint, link masses
  within 5 %, viscous friction up to 0.2 N m s/rad, a disturbance of up to 2 N per axis at any
  time of the first 4 s, a burst of up to 3 missed control cycles, and each cycle's command
  up to half a period late.
parameters:
  sensing.latency_steps:
    distribution: integer
    low: 0
    high: 2
    source: >-
      ASSUMPTION: the Gen3's low-level loop runs at 1 kHz over Ethernet (Kinova's specification,
      thesis Table 2); a cyclic client sees its feedback one to two cycles late when a frame is
      queued behind another, so up to 2 samples beyond the loop's own one.
  sensing.torque_noise_std:
    distribution: uniform
    low: 0.0
    high: 0.1
    per_joint: true
    source: >-
      ASSUMPTION: Kinova publishes no noise figure for its actuators' joint torque sensors; 0.1 N m
      std is about 1 % of the small actuators' 9 N m peak torque (GEN3_URDF_V12 effort limit), the
      order of strain-gauge joint torque sensors of lightweight arms. Each joint's sensor its
      own noise (drawn per joint).
  sensing.torque_bias:
    distribution: uniform
    low: -0.2
    high: 0.2
    per_joint: true
    source: >-
      ASSUMPTION: offset drift of a strain-gauge torque sensor between calibrations (zeroing at
      start-up); 0.2 N m is about 2 % of the small actuators' 9 N m peak torque.
  sensing.torque_scale:
    distribution: uniform
    low: 0.98
    high: 1.02
    per_joint: true
    source: >-
      ASSUMPTION: the gain of each joint's strain-gauge torque sensor off by up to 2 % after
      calibration (Kinova publishes no accuracy figure for it); at the 14 N m a large actuator
      carries in the clamp, 2 % is 0.28 N m, the size of the bias above.
  world.link_mass_scale:
    distribution: uniform
    low: 0.95
    high: 1.05
    per_joint: true
    source: >-
      ASSUMPTION: each moving link's mass and inertia (scaled together) within 5 % of the model
      file's, which comes from the manufacturer's CAD (GEN3_URDF_V12); cables and covers the
      CAD leaves out.
  world.viscous_friction:
    distribution: uniform
    low: 0.0
    high: 0.2
    per_joint: true
    source: >-
      ASSUMPTION: unmodelled viscous friction of a harmonic-drive joint, up to 0.2 N m s/rad;
      at the path's joint speeds (below 0.2 rad/s) that is below 0.04 N m, small beside the
      Coulomb part.
  push.force:
    distribution: uniform
    low: -2.0
    high: 2.0
    per_joint: true
    source: >-
      ASSUMPTION: the disturbance on the tool (the scenario's push, nominally 2 N along the
      path) in any direction, up to 2 N on each axis (3.5 N at the box's corners): a hand or a
      cable resting on the tool.
  push.start:
    distribution: uniform
    low: 0.0
    high: 4.0
    source: >-
      ASSUMPTION: when the disturbance begins; up to 4 s, so that its 2 s can overlap the
      contact (the clamp closes at about 4-5 s), where the nominal has it before the motion.
  faults.missed_cycles:
    distribution: integer
    low: 0
    high: 3
    source: >-
      ASSUMPTION: a burst of up to 3 consecutive control cycles whose command never reaches the
      arm (frames lost on the 1 kHz Ethernet link, Kinova's low-level loop, thesis Table 2); a
      burst of 20 is in the single-fault list instead.
  world.command_jitter:
    distribution: uniform
    low: 0.0
    high: 0.0005
    source: >-
      ASSUMPTION: control-period jitter of the client's 1 kHz loop (Kinova's low-level loop,
      thesis Table 2; Kinova publishes no jitter figure): each cycle's command reaches the arm up
      to half a period late, the previous command acting until then; a whole period late is a
      missed cycle (faults.missed_cycles).
  faults.start_time:
    distribution: uniform
    low: 0.0
    high: 6.0
    source: >-
      ASSUMPTION: when the missed-cycle burst happens: any time of the motion and the contact.
  world.payload_mass:
    distribution: uniform
    low: 0.0
    high: 0.5
    source: >-
      ASSUMPTION: an unmodelled tool or adapter at the flange, up to 1/8 of the 4 kg rated
      continuous payload (Kinova, thesis Table 2); the controller compensates only the nominal
      gravity.
  world.coulomb_friction:
    distribution: uniform
    low: 0.0
    high: 0.5
    per_joint: true
    source: >-
      ASSUMPTION: residual friction of a harmonic-drive joint after the drive's own friction
      compensation, not in the estimator's model; 0.5 N m is about 1.3 % of the large actuators'
      39 N m peak torque (GEN3_URDF_V12 effort limit).
  world.rotor_inertia_scale:
    distribution: uniform
    low: 0.7
    high: 1.3
    per_joint: true
    source: >-
      ASSUMPTION: the nominal rotor inertia is the MuJoCo Menagerie Gen3 armature and the gear
      ratio of 100 is assumed (hrisafe.models.gen3.ActuatorModel); +-30 % of the reflected
      inertia covers both. The thesis's gains stay stable down to about 1/8 of it.
  human.stiffness_scale:
    distribution: uniform
    low: 0.75
    high: 1.25
    source: >-
      ASSUMPTION: ISO/TS 15066 Annex A (Table A.3) gives one effective spring constant per body
      region, from a study population; people differ around it. +-25 % is this project's band.
  human.mass_scale:
    distribution: uniform
    low: 0.75
    high: 1.25
    source: >-
      ASSUMPTION: ISO/TS 15066 Annex A (Table A.3) gives one effective mass per body region;
      +-25 % for people who differ from the study population.
  human.approach_angle:
    distribution: uniform
    low: -0.26
    high: 0.26
    source: >-
      ASSUMPTION: a person does not present the body square to the tool's path; the face's
      normal within 15 degrees (0.26 rad) of the approach, about the vertical. The thesis's
      setup and ISO/TS 15066 Annex A's one-dimensional model take it square (0).
  human.wall_gap:
    distribution: uniform
    low: 0.0
    high: 0.02
    source: >-
      ASSUMPTION: the clamping gap (clamping scenarios only): a hand or forearm resting near
      the table or fixture that clamps it rather than on it; up to 2 cm, about a finger's
      thickness. 0 (pinned from the start) is the nominal, the thesis's setting and, for a
      press the admittance yields to, the worst case: the gap shortens the press by its width.
corners:
  all_at_worst:
    sensing.latency_steps: 2
    sensing.torque_noise_std: 0.1
    sensing.torque_bias: -0.2
    world.payload_mass: 0.5
    world.coulomb_friction: 0.5
    human.stiffness_scale: 1.25
    human.mass_scale: 1.25
