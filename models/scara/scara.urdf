<?xml version="1.0"?>
<!-- A SCARA arm (R R P R), sized like a 0.6 m-reach industrial SCARA; solid primitive
     shapes, inertias of solid boxes and cylinders (estimated). The quill (joint_3) is
     prismatic along −z, so the Δ = 0 case of the paper's twist (eq. 13) is exercised. -->
<robot name="scara">
  <material name="white"><color rgba="0.92 0.92 0.92 1"/></material>
  <material name="dark"><color rgba="0.25 0.25 0.28 1"/></material>
  <link name="base">
    <visual><origin xyz="0 0 0.2" rpy="0 0 0"/><geometry><cylinder radius="0.09" length="0.4"/></geometry><material name="dark"/></visual>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="base"/><child link="arm_1"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="100" velocity="7"/>
  </joint>
  <link name="arm_1">
    <visual><origin xyz="0.175 0 0.04" rpy="0 0 0"/><geometry><box size="0.45 0.12 0.08"/></geometry><material name="white"/></visual>
    <inertial>
      <origin xyz="0.175 0 0.04" rpy="0 0 0"/>
      <mass value="6"/>
      <inertia ixx="0.0104" iyy="0.10445" izz="0.10845" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="joint_2" type="revolute">
    <parent link="arm_1"/><child link="arm_2"/>
    <origin xyz="0.35 0 0.08" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="50" velocity="9"/>
  </joint>
  <link name="arm_2">
    <visual><origin xyz="0.125 0 0.035" rpy="0 0 0"/><geometry><box size="0.35 0.1 0.07"/></geometry><material name="white"/></visual>
    <inertial>
      <origin xyz="0.125 0 0.035" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.00434583" iyy="0.0371583" izz="0.0386458" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="joint_3" type="prismatic">
    <parent link="arm_2"/><child link="quill"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/><axis xyz="0 0 -1"/>
    <limit lower="0" upper="0.2" effort="200" velocity="1.1"/>
  </joint>
  <link name="quill">
    <visual><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.012" length="0.3"/></geometry><material name="dark"/></visual>
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0045216" iyy="0.0045216" izz="4.32e-05" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="joint_4" type="revolute">
    <parent link="quill"/><child link="tool"/>
    <origin xyz="0 0 -0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.28" upper="6.28" effort="10" velocity="25"/>
  </joint>
  <link name="tool">
    <visual><origin xyz="0 0 -0.015" rpy="0 0 0"/><geometry><cylinder radius="0.03" length="0.03"/></geometry><material name="dark"/></visual>
    <inertial>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="9e-05" iyy="9e-05" izz="0.000135" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
</robot>
