<?xml version="1.0"?>
<!-- Kinova Gen3 7-DoF (no gripper, no vision module), written by the hrisafe project.
     Kinematic and inertial parameters: Kinova's published robot description GEN3_URDF_V12
     (ros_kortex, kortex_description/arms/gen3/7dof), as collected in
     shared/reference/kinova_gen3_7dof.yaml. Position and velocity limits: Kinova's newer
     description (ros2_kortex gen3_macro.xacro), operational values. Geometry (cylinders and the
     spherical tool tip) is this project's own simplification, sized like the real links; each
     link collides as a capsule (the cylinder's segment with hemispherical ends), whose point
     contact with a person's face is smooth everywhere (a cylinder's rim is not).
     Actuators: one per joint, joint torque in [N m]; rotor inertia, gear ratio and joint damping
     are set by hrisafe.models.gen3.ActuatorModel at load time (see that module for sources). -->
<robot name="gen3_7dof">
  <link name="base_link">
    <inertial>
      <origin xyz="-0.000648 -0.000166 0.084487" rpy="0 0 0"/>
      <mass value="1.697"/>
      <inertia ixx="0.004622" iyy="0.004495" izz="0.002079" ixy="9e-06" ixz="6e-05" iyz="9e-06"/>
    </inertial>
    <visual name="base_link_visual">
      <origin xyz="0 0 0.078215" rpy="-0.000000 0.000000 0"/>
      <geometry><cylinder radius="0.045" length="0.156430"/></geometry>
      <material name="grey"><color rgba="0.75 0.75 0.78 1"/></material>
    </visual>
    <collision name="base_link_collision">
      <origin xyz="0 0 0.078215" rpy="-0.000000 0.000000 0"/>
      <geometry><drake:capsule radius="0.045" length="0.156430"/></geometry>
    </collision>
  </link>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="-2.3e-05 -0.010364 -0.07336" rpy="0 0 0"/>
      <mass value="1.3773"/>
      <inertia ixx="0.00457" iyy="0.004831" izz="0.001409" ixy="1e-06" ixz="2e-06" iyz="0.000448"/>
    </inertial>
    <visual name="shoulder_link_visual">
      <origin xyz="0 0.0026875 -0.06419" rpy="-0.041843 3.141593 0"/>
      <geometry><cylinder radius="0.045" length="0.128492"/></geometry>
      <material name="grey"><color rgba="0.75 0.75 0.78 1"/></material>
    </visual>
    <collision name="shoulder_link_collision">
      <origin xyz="0 0.0026875 -0.06419" rpy="-0.041843 3.141593 0"/>
      <geometry><drake:capsule radius="0.045" length="0.128492"/></geometry>
    </collision>
  </link>
  <link name="half_arm_1_link">
    <inertial>
      <origin xyz="-4.4e-05 -0.09958 -0.013278" rpy="0 0 0"/>
      <mass value="1.1636"/>
      <inertia ixx="0.011088" iyy="0.001072" izz="0.011255" ixy="5e-06" ixz="0.0" iyz="-0.000691"/>
    </inertial>
    <visual name="half_arm_1_link_visual">
      <origin xyz="0 -0.10519 -0.0031875" rpy="1.540503 3.141593 0"/>
      <geometry><cylinder radius="0.045" length="0.210477"/></geometry>
      <material name="grey"><color rgba="0.75 0.75 0.78 1"/></material>
    </visual>
    <collision name="half_arm_1_link_collision">
      <origin xyz="0 -0.10519 -0.0031875" rpy="1.540503 3.141593 0"/>
      <geometry><drake:capsule radius="0.045" length="0.210477"/></geometry>
    </collision>
  </link>
  <link name="half_arm_2_link">
    <inertial>
      <origin xyz="-4.4e-05 -0.006641 -0.117892" rpy="0 0 0"/>
      <mass value="1.1636"/>
      <inertia ixx="0.010932" iyy="0.011127" izz="0.001043" ixy="0.0" ixz="-7e-06" iyz="0.000606"/>
    </inertial>
    <visual name="half_arm_2_link_visual">
      <origin xyz="0 0.0031875 -0.10519" rpy="-0.030293 3.141593 0"/>
      <geometry><cylinder radius="0.045" length="0.210477"/></geometry>
      <material name="grey"><color rgba="0.75 0.75 0.78 1"/></material>
    </visual>
    <collision name="half_arm_2_link_collision">
      <origin xyz="0 0.0031875 -0.10519" rpy="-0.030293 3.141593 0"/>
      <geometry><drake:capsule radius="0.045" length="0.210477"/></geometry>
    </collision>
  </link>
  <link name="forearm_link">
    <inertial>
      <origin xyz="-1.8e-05 -0.075478 -0.015006" rpy="0 0 0"/>
      <mass value="0.9302"/>
      <inertia ixx="0.008147" iyy="0.000631" izz="0.008316" ixy="-1e-06" ixz="0.0" iyz="-0.0005"/>
    </inertial>
    <visual name="forearm_link_visual">
      <origin xyz="0 -0.104215 -0.0031875" rpy="1.540220 3.141593 0"/>
      <geometry><cylinder radius="0.04" length="0.208527"/></geometry>
      <material name="grey"><color rgba="0.75 0.75 0.78 1"/></material>
    </visual>
    <collision name="forearm_link_collision">
      <origin xyz="0 -0.104215 -0.0031875" rpy="1.540220 3.141593 0"/>
      <geometry><drake:capsule radius="0.04" length="0.208527"/></geometry>
    </collision>
  </link>
  <link name="spherical_wrist_1_link">
    <inertial>
      <origin xyz="1e-06 -0.009432 -0.063883" rpy="0 0 0"/>
      <mass value="0.6781"/>
      <inertia ixx="0.001596" iyy="0.001607" izz="0.000399" ixy="0.0" ixz="0.0" iyz="0.000256"/>
    </inertial>
    <visual name="spherical_wrist_1_link_visual">
      <origin xyz="0 8.7525e-05 -0.052965" rpy="-0.001653 3.141593 0"/>
      <geometry><cylinder radius="0.035" length="0.105930"/></geometry>
      <material name="grey"><color rgba="0.75 0.75 0.78 1"/></material>
    </visual>
    <collision name="spherical_wrist_1_link_collision">
      <origin xyz="0 8.7525e-05 -0.052965" rpy="-0.001653 3.141593 0"/>
      <geometry><drake:capsule radius="0.035" length="0.105930"/></geometry>
    </collision>
  </link>
  <link name="spherical_wrist_2_link">
    <inertial>
      <origin xyz="1e-06 -0.045483 -0.00965" rpy="0 0 0"/>
      <mass value="0.6781"/>
      <inertia ixx="0.001641" iyy="0.00041" izz="0.001641" ixy="0.0" ixz="0.0" iyz="-0.000278"/>
    </inertial>
    <visual name="spherical_wrist_2_link_visual">
      <origin xyz="0 -0.052965 -8.7525e-05" rpy="1.569144 3.141593 0"/>
      <geometry><cylinder radius="0.035" length="0.105930"/></geometry>
      <material name="grey"><color rgba="0.75 0.75 0.78 1"/></material>
    </visual>
    <collision name="spherical_wrist_2_link_collision">
      <origin xyz="0 -0.052965 -8.7525e-05" rpy="1.569144 3.141593 0"/>
      <geometry><drake:capsule radius="0.035" length="0.105930"/></geometry>
    </collision>
  </link>
  <link name="bracelet_link">
    <inertial>
      <origin xyz="-0.000281 -0.011402 -0.029798" rpy="0 0 0"/>
      <mass value="0.5006"/>
      <inertia ixx="0.000587" iyy="0.000369" izz="0.000609" ixy="3e-06" ixz="3e-06" iyz="0.000118"/>
    </inertial>
    <visual name="bracelet_link_visual">
      <origin xyz="0 0 -0.0307625" rpy="-0.000000 3.141593 0"/>
      <geometry><cylinder radius="0.035" length="0.061525"/></geometry>
      <material name="grey"><color rgba="0.75 0.75 0.78 1"/></material>
    </visual>
    <collision name="bracelet_link_collision">
      <origin xyz="0 0 -0.0307625" rpy="-0.000000 3.141593 0"/>
      <geometry><drake:capsule radius="0.035" length="0.061525"/></geometry>
    </collision>
  </link>
  <link name="end_effector">
    <!-- Tool tip: a sphere of radius 0.02 m whose centre sits 0.02 m along +z of this frame,
         so its foremost point is 0.04 m ahead of the tool flange. Massless (no payload). -->
    <visual name="tool_tip_visual">
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
      <material name="orange"><color rgba="0.95 0.55 0.1 1"/></material>
    </visual>
    <collision name="tool_tip">
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
  </link>
  <joint name="joint_1" type="continuous">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.15643" rpy="3.1416 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="39" velocity="1.3963"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <parent link="shoulder_link"/>
    <child link="half_arm_1_link"/>
    <origin xyz="0 0.005375 -0.12838" rpy="1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.24" upper="2.24" effort="39" velocity="1.3963"/>
  </joint>
  <joint name="joint_3" type="continuous">
    <parent link="half_arm_1_link"/>
    <child link="half_arm_2_link"/>
    <origin xyz="0 -0.21038 -0.006375" rpy="-1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="39" velocity="1.3963"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <parent link="half_arm_2_link"/>
    <child link="forearm_link"/>
    <origin xyz="0 0.006375 -0.21038" rpy="1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.57" upper="2.57" effort="39" velocity="1.3963"/>
  </joint>
  <joint name="joint_5" type="continuous">
    <parent link="forearm_link"/>
    <child link="spherical_wrist_1_link"/>
    <origin xyz="0 -0.20843 -0.006375" rpy="-1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="9" velocity="1.2218"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <parent link="spherical_wrist_1_link"/>
    <child link="spherical_wrist_2_link"/>
    <origin xyz="0 0.00017505 -0.10593" rpy="1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09" upper="2.09" effort="9" velocity="1.2218"/>
  </joint>
  <joint name="joint_7" type="continuous">
    <parent link="spherical_wrist_2_link"/>
    <child link="bracelet_link"/>
    <origin xyz="0 -0.10593 -0.00017505" rpy="-1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="9" velocity="1.2218"/>
  </joint>
  <joint name="end_effector" type="fixed">
    <parent link="bracelet_link"/>
    <child link="end_effector"/>
    <origin xyz="0 0 -0.061525" rpy="3.14159265358979 0 0"/>
  </joint>
  <transmission name="joint_1_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_1"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="actuator_1"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="joint_2_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_2"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="actuator_2"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="joint_3_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_3"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="actuator_3"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="joint_4_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_4"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="actuator_4"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="joint_5_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_5"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="actuator_5"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="joint_6_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_6"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="actuator_6"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="joint_7_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_7"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="actuator_7"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <drake:collision_filter_group name="arm_links">
    <drake:member link="base_link"/>
    <drake:member link="shoulder_link"/>
    <drake:member link="half_arm_1_link"/>
    <drake:member link="half_arm_2_link"/>
    <drake:member link="forearm_link"/>
    <drake:member link="spherical_wrist_1_link"/>
    <drake:member link="spherical_wrist_2_link"/>
    <drake:member link="bracelet_link"/>
    <drake:member link="end_effector"/>
    <drake:ignored_collision_filter_group name="arm_links"/>
  </drake:collision_filter_group>
</robot>
