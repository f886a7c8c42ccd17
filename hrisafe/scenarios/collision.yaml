# Move to position into a free body region (a transient contact, then a press), 35 N stop armed.
#
# move_to_position (thesis 6.2) with a body region on the tool's path, free to move: a transient
# contact (ISO/TS 15066 Annex A two-body model), after which the tool, still moving, presses the
# region against its weak return spring (a quasi-static contact, judged against that limit). Default region: the thesis's 35 N case,
# thesis_table_1 neck_front_larynx (CSF 35 N, CC 10 N/mm); its effective mass m_H = 1.2 kg is
# the ISO/TS 15066 Table A.3 value of the matching region "neck". The 35 N stop is armed.
task: cartesian
duration: 12.0
trajectory:
  start: [0.447, 0.003, 0.431]   # [m] p_home
  goal: [0.447, -0.251, 0.431]   # [m] p_desired
  speed: 0.03                    # [m/s]
  start_time: 0.5                # [s]
human:
  mode: collision
  region: neck_front_larynx
  table: thesis_table_1
  position: [0.447, -0.12, 0.431]  # [m] point of the region's face, on the path
safety:
  stop_threshold: 35.0           # [N] thesis section 6.2.2
  stop: true
