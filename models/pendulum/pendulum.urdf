<?xml version="1.0"?>
<!-- One rigid body about a fixed vertical axis: the closed forms of MATH.md §8.
     Moment of inertia about the axis: 2 kg · (0.3 m)² + 0.521 kg·m² = 0.701 kg·m²,
     the value the peaks reported by Negrean, Kacso and Cristea (2015) imply. -->
<robot name="pendulum">
  <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
  <material name="red"><color rgba="0.80 0.20 0.15 1"/></material>
  <link name="base">
    <visual><origin xyz="0 0 -0.06" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry><material name="grey"/></visual>
  </link>
  <joint name="joint" type="continuous">
    <parent link="base"/>
    <child link="arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="arm">
    <visual><origin xyz="0.3 0 0" rpy="0 0 0"/><geometry><box size="0.6 0.06 0.02"/></geometry><material name="red"/></visual>
    <inertial>
      <origin xyz="0.3 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.3" iyy="0.3" izz="0.521" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
</robot>
