# Joint 6 adaptive admittance, the other joints held (thesis 5.1).
#
# Thesis section 5.1 "Control of a Joint with Adaptive Admittance": joint 6 (chosen for its
# similarity with a human elbow) follows an adaptive admittance driven by the external torque on
# it, estimated from the joint torques; Drake's JointStiffnessController holds the other joints
# at the Kortex Home pose. A person applies 1.5 N m on joint 6 for 2 s.
task: joint_admittance
duration: 5.0
joint_admittance:
  joint: 6
  push_torque: 1.5               # [N m]
  push_start: 0.5                # [s]
  push_duration: 2.0             # [s]
