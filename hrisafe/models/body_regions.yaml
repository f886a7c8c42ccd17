# Biomechanical limits of human body regions for power-and-force-limited (PFL) contact.
#
# This is hrisafe's data file, loaded by hrisafe/models/body_regions.py into BodyRegion records.
# It holds two published tables side by side. They are not merged: they come from different
# editions of the same body model and disagree in places, so every result names the table it
# used. The default is iso_ts_15066.
#
# Units as written in the published tables (the loader converts to SI where it says so):
#   forces [N], pressures [N/cm^2], spring / compression constants [N/mm] (loader: x 1000 -> N/m),
#   effective masses [kg].
#
# Table iso_ts_15066 - ISO/TS 15066:2016, Annex A (informative):
#   quasi_static_force       Table A.2, column "quasi-static contact: maximum permissible force".
#   transient_factor         Table A.2, column "transient contact: maximum permissible force
#                            multiplier" (the note under Table A.2: transient values may be at
#                            least twice the quasi-static ones). null = not given: for
#                            skull/forehead, face and neck the factor could not be confirmed from
#                            a public source, so hrisafe treats transient contact with these
#                            regions as not permitted (see shared/reference/body_regions.yaml).
#                            The same multiplier is applied to the pressure limits.
#   spring_constant          Table A.3, column "effective spring constant K" [N/mm].
#   effective_mass           Table A.3, column "effective mass m_H" [kg].
#   pressure                 Table A.2, column "quasi-static contact: maximum permissible
#                            pressure" [N/cm^2], one entry per specific body area of the region
#                            keyed by the body area's name in Table A.2. For hands/fingers the
#                            dominant-hand values are kept.
#
# Table thesis_table_1 - Table 1 of the thesis (A. Abbate, "Development of a robot control system
#   for safe and natural Human-Robot interaction", Master's thesis, Politecnico di Torino, 2021,
#   section 2.4 "Injury Severity Criteria"), which
#   reproduces the IFA/BGIA body model (BG/BGIA recommendations, 15 individual body regions):
#   csf  clamping/squeezing force [N]      -> BodyRegion.quasi_static_force
#   imf  impact force [N]                  -> BodyRegion.transient_force
#   psp  pressure/surface pressing [N/cm^2] -> BodyRegion.pressure_limits["psp"]; the thesis
#        defines PSP as the limit "in the case of both IMF and CSF", so the transient pressure
#        factor of this table is 1.
#   cc   compression constant [N/mm]       -> BodyRegion.spring_constant (x 1000 -> N/m)
#   Table 1 gives no effective masses. `iso_region` names the ISO/TS 15066 region whose Table A.3
#   m_H is used instead; `mass_note` says why when the match is not one-to-one (ASSUMPTION).
#   Region 1.4 "neck (front/larynx)" CSF = 35 N is the thesis's 35 N stop threshold.
#
# Names. Each body part has one canonical name in both tables: the ISO/TS 15066 name where both
# tables have the part (hand_fingers, abdomen, lower_arm_wrist, thighs_knees, lower_legs), the
# thesis's where only Table 1 has it (neck_sides, neck_front_larynx, buttocks, feet_toes). Each row
# lists `aliases`, other names that select it in that table: the other table's name for the same
# part (hand_finger, belly, ...), and, where a table has one row for a part the other splits, the
# finer parts it covers. ISO/TS 15066 Table A.2 has one neck row (neck muscle, seventh neck
# muscle): neck_front_larynx and neck_sides select it there. The thesis's Table 1 splits the neck
# into sides (1.3) and front/larynx (1.4): an unqualified `neck` selects the front/larynx row,
# the more restrictive one (35 N). Aliases never name a region of their own table.

default_table: iso_ts_15066

tables:
  iso_ts_15066:
    source: >-
      ISO/TS 15066:2016 Annex A: forces and pressures Table A.2, spring constants and effective
      masses Table A.3
    regions:
      skull_forehead:
        quasi_static_force: 130   # [N] Table A.2, skull and forehead
        transient_factor: null    # Table A.2: not confirmed -> transient contact not permitted
        spring_constant: 150      # [N/mm] Table A.3, skull/forehead
        effective_mass: 4.4       # [kg] Table A.3, skull/forehead
        pressure:                 # [N/cm^2] Table A.2, quasi-static, per body area
          middle_of_forehead: 130
          temple: 110
      face:
        quasi_static_force: 65    # [N] Table A.2, face
        transient_factor: null    # Table A.2: not confirmed -> transient contact not permitted
        spring_constant: 75       # [N/mm] Table A.3, face
        effective_mass: 4.4       # [kg] Table A.3, face (the head's mass)
        pressure:
          masticatory_muscle: 110
      neck:
        aliases: [neck_front_larynx, neck_sides]  # Table A.2 has one neck row
        note: >-
          Table A.2 has one neck row (neck muscle, seventh neck muscle); the front of the neck
          (larynx) and its sides are not separate regions there
        quasi_static_force: 150   # [N] Table A.2, neck
        transient_factor: null    # Table A.2: not confirmed -> transient contact not permitted
        spring_constant: 50       # [N/mm] Table A.3, neck
        effective_mass: 1.2       # [kg] Table A.3, neck
        pressure:
          neck_muscle: 140
          seventh_neck_muscle: 210
      back_shoulders:
        quasi_static_force: 210   # [N] Table A.2, back and shoulders
        transient_factor: 2       # Table A.2, transient multiplier
        spring_constant: 35       # [N/mm] Table A.3, back/shoulders
        effective_mass: 40        # [kg] Table A.3, back/shoulders
        pressure:
          shoulder_joint: 160
          fifth_lumbar_vertebra: 210
      chest:
        quasi_static_force: 140   # [N] Table A.2, chest
        transient_factor: 2       # Table A.2, transient multiplier
        spring_constant: 25       # [N/mm] Table A.3, chest
        effective_mass: 40        # [kg] Table A.3, chest
        pressure:
          sternum: 120
          pectoral_muscle: 170
      abdomen:
        aliases: [belly]
        quasi_static_force: 110   # [N] Table A.2, abdomen
        transient_factor: 2       # Table A.2, transient multiplier
        spring_constant: 10       # [N/mm] Table A.3, abdomen
        effective_mass: 40        # [kg] Table A.3, abdomen
        pressure:
          abdominal_muscle: 140
      pelvis:
        quasi_static_force: 180   # [N] Table A.2, pelvis
        transient_factor: 2       # Table A.2, transient multiplier
        spring_constant: 25       # [N/mm] Table A.3, pelvis
        effective_mass: 40        # [kg] Table A.3, pelvis
        pressure:
          pelvic_bone: 210
      upper_arm_elbow:
        quasi_static_force: 150   # [N] Table A.2, upper arms and elbow joints
        transient_factor: 2       # Table A.2, transient multiplier
        spring_constant: 30       # [N/mm] Table A.3, upper arms and elbow joints
        effective_mass: 3         # [kg] Table A.3, upper arms and elbow joints
        pressure:
          deltoid_muscle: 190
          humerus: 220
      lower_arm_wrist:
        aliases: [lower_arm_hand_joint]
        quasi_static_force: 160   # [N] Table A.2, lower arms and wrist joints
        transient_factor: 2       # Table A.2, transient multiplier
        spring_constant: 40       # [N/mm] Table A.3, lower arms and wrist joints
        effective_mass: 2         # [kg] Table A.3, lower arms and wrist joints
        pressure:
          radial_bone: 190
          forearm_muscle: 180
          arm_nerve: 180
      hand_fingers:
        aliases: [hand_finger]
        quasi_static_force: 140   # [N] Table A.2, hands and fingers
        transient_factor: 2       # Table A.2, transient multiplier
        spring_constant: 75       # [N/mm] Table A.3, hands and fingers
        effective_mass: 0.6       # [kg] Table A.3, hands and fingers
        pressure:                 # dominant hand
          forefinger_pad: 300
          forefinger_end_joint: 280
          thenar_eminence: 200
          palm: 260
          back_of_hand: 200
      thighs_knees:
        aliases: [thigh_knee]
        quasi_static_force: 220   # [N] Table A.2, thighs and knees
        transient_factor: 2       # Table A.2, transient multiplier
        spring_constant: 50       # [N/mm] Table A.3, thighs and knees
        effective_mass: 75        # [kg] Table A.3, thighs and knees
        pressure:
          thigh_muscle: 250
          kneecap: 220
      lower_legs:
        aliases: [lower_leg]
        quasi_static_force: 130   # [N] Table A.2, lower legs
        transient_factor: 2       # Table A.2, transient multiplier
        spring_constant: 60       # [N/mm] Table A.3, lower legs
        effective_mass: 75        # [kg] Table A.3, lower legs
        pressure:
          middle_of_shin: 220
          calf_muscle: 210

  thesis_table_1:
    source: >-
      A. Abbate, "Development of a robot control system for safe and natural Human-Robot
      interaction", Master's thesis, Politecnico di Torino, 2021, section 2.4, Table 1 (IFA/BGIA
      body model): CSF, IMF, PSP, CC; effective
      masses m_H from ISO/TS 15066:2016 Table A.3 of the matching ISO region
    regions:
      # Columns of Table 1: csf [N], imf [N], psp [N/cm^2], cc [N/mm]; row codes in comments.
      skull_forehead:       # 1.1 Skull/Forehead
        {csf: 130, imf: 175, psp: 30, cc: 150, iso_region: skull_forehead}
      face:                 # 1.2 Face
        {csf: 65, imf: 90, psp: 20, cc: 75, iso_region: face}
      neck_sides:           # 1.3 Neck (sides/neck)
        {csf: 145, imf: 190, psp: 50, cc: 50, iso_region: neck}
      neck_front_larynx:    # 1.4 Neck (front/larynx); the table's most restrictive neck row
        {csf: 35, imf: 35, psp: 10, cc: 10, iso_region: neck, aliases: [neck]}
      back_shoulders:       # 2.1 Back/Shoulders
        {csf: 210, imf: 250, psp: 70, cc: 35, iso_region: back_shoulders}
      chest:                # 2.2 Chest
        {csf: 140, imf: 210, psp: 45, cc: 25, iso_region: chest}
      abdomen:              # 2.3 Belly
        {csf: 110, imf: 160, psp: 35, cc: 10, iso_region: abdomen, aliases: [belly]}
      pelvis:               # 2.4 Pelvis
        {csf: 180, imf: 250, psp: 75, cc: 25, iso_region: pelvis}
      buttocks:             # 2.5 Buttocks
        csf: 210
        imf: 250
        psp: 80
        cc: 15
        iso_region: pelvis
        mass_note: >-
          ASSUMPTION: Table A.3 has no buttocks entry; the pelvis (40 kg), the trunk segment the
          buttocks belong to, is used
      upper_arm_elbow:      # 3.1 Upper arm/Elbow joint
        {csf: 150, imf: 190, psp: 50, cc: 30, iso_region: upper_arm_elbow}
      lower_arm_wrist:      # 3.2 Lower arm/Hand joint
        csf: 160
        imf: 220
        psp: 50
        cc: 40
        iso_region: lower_arm_wrist
        aliases: [lower_arm_hand_joint]
      hand_fingers:         # 3.3 Hand/Finger
        {csf: 135, imf: 180, psp: 60, cc: 75, iso_region: hand_fingers, aliases: [hand_finger]}
      thighs_knees:         # 4.1 Thigh/Knee
        {csf: 220, imf: 250, psp: 80, cc: 50, iso_region: thighs_knees, aliases: [thigh_knee]}
      lower_legs:           # 4.2 Lower leg
        {csf: 140, imf: 170, psp: 45, cc: 60, iso_region: lower_legs, aliases: [lower_leg]}
      feet_toes:            # 4.3 Feet/Toes/Joint
        aliases: [feet_toes_joint]
        csf: 125
        imf: 160
        psp: 45
        cc: 75
        iso_region: lower_legs
        mass_note: >-
          ASSUMPTION: ISO/TS 15066 covers no feet; the lower legs' 75 kg of Table A.3 (the whole
          leg's effective mass) is used
