<?xml version="1.0"?>
<!-- FANUC LR Mate 200iC/5H, 5 axes. Written by appell_make_models: do not edit by hand.
     Joint origins, axes, limits and speeds: see README.md beside this file. Masses: the
     26 kg robot mass at one uniform density over the link meshes (an estimate); centres
     of mass and inertias computed from the meshes. -->
<robot name="fanuc_lrmate200ic5h">
  <material name="fanuc_white"><color rgba="0.93 0.93 0.90 1"/></material>
  <material name="steel"><color rgba="0.45 0.46 0.48 1"/></material>
  <link name="base_link">
    <visual><geometry><mesh filename="meshes/base_link.stl"/></geometry><material name="steel"/></visual>
    <collision><geometry><mesh filename="meshes/base_link.stl"/></geometry></collision>
    <inertial>
      <origin xyz="-6.71461e-19 -2.03727e-18 0.0932493" rpy="0 0 0"/>
      <mass value="7.79624"/>
      <inertia ixx="0.0415897" ixy="-1.65077e-19" ixz="-4.07187e-19" iyy="0.0415897" iyz="1.72243e-18" izz="0.0303718"/>
    </inertial>
  </link>
  <link name="link_1">
    <visual><geometry><mesh filename="meshes/link_1.stl"/></geometry><material name="fanuc_white"/></visual>
    <collision><geometry><mesh filename="meshes/link_1.stl"/></geometry></collision>
    <inertial>
      <origin xyz="0.00914878 0.00552679 -0.0354946" rpy="0 0 0"/>
      <mass value="7.05457"/>
      <inertia ixx="0.0433213" ixy="-0.00256748" ixz="-0.00310261" iyy="0.0405756" iyz="-0.0013839" izz="0.0415488"/>
    </inertial>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/><child link="link_1"/>
    <origin xyz="0 0 0.330" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" effort="0" velocity="6.1087"/>
  </joint>
  <link name="link_2">
    <visual><geometry><mesh filename="meshes/link_2.stl"/></geometry><material name="fanuc_white"/></visual>
    <collision><geometry><mesh filename="meshes/link_2.stl"/></geometry></collision>
    <inertial>
      <origin xyz="-6.97482e-11 -2.32494e-10 0.0749294" rpy="0 0 0"/>
      <mass value="4.32456"/>
      <inertia ixx="0.0340903" ixy="-8.26302e-20" ixz="2.24583e-11" iyy="0.0340347" iyz="1.05351e-10" izz="0.00673539"/>
    </inertial>
  </link>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/><child link="link_2"/>
    <origin xyz="0.075 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0472" upper="2.4435" effort="0" velocity="6.1087"/>
  </joint>
  <link name="link_3">
    <visual><geometry><mesh filename="meshes/link_3.stl"/></geometry><material name="fanuc_white"/></visual>
    <collision><geometry><mesh filename="meshes/link_3.stl"/></geometry></collision>
    <inertial>
      <origin xyz="0.0534823 -1.56298e-11 0.0233628" rpy="0 0 0"/>
      <mass value="5.88477"/>
      <inertia ixx="0.0127065" ixy="1.03453e-11" ixz="-0.014252" iyy="0.0804108" iyz="2.36888e-12" izz="0.0778322"/>
    </inertial>
  </link>
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/><child link="link_3"/>
    <origin xyz="0 0 0.300" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.4784" upper="4.0143" effort="0" velocity="6.9813"/>
  </joint>
  <link name="link_4">
    <visual><geometry><mesh filename="meshes/link_4.stl"/></geometry><material name="fanuc_white"/></visual>
    <collision><geometry><mesh filename="meshes/link_4.stl"/></geometry></collision>
    <inertial>
      <origin xyz="0.0188587 -2.02203e-20 -7.06646e-19" rpy="0 0 0"/>
      <mass value="0.873394"/>
      <inertia ixx="0.000766418" ixy="-5.00513e-21" ixz="-1.91828e-20" iyy="0.00110294" iyz="-8.08074e-21" izz="0.00134413"/>
    </inertial>
  </link>
  <joint name="joint_4" type="revolute">
    <parent link="link_3"/><child link="link_4"/>
    <origin xyz="0.320 0 0.075" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0944" upper="2.0944" effort="0" velocity="7.854"/>
  </joint>
  <link name="link_5">
    <visual><geometry><mesh filename="meshes/link_5.stl"/></geometry><material name="steel"/></visual>
    <collision><geometry><mesh filename="meshes/link_5.stl"/></geometry></collision>
    <inertial>
      <origin xyz="0.00746559 -1.042e-18 3.5421e-18" rpy="0 0 0"/>
      <mass value="0.0664557"/>
      <inertia ixx="2.66607e-05" ixy="6.80658e-22" ixz="1.83484e-21" iyy="1.49139e-05" iyz="-8.98444e-22" izz="1.49139e-05"/>
    </inertial>
  </link>
  <joint name="joint_5" type="revolute">
    <parent link="link_4"/><child link="link_5"/>
    <origin xyz="0.080 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-6.285" upper="6.285" effort="0" velocity="12.5664"/>
  </joint>
  <!-- The tool flange face (ISO 9409), where payloads attach. -->
  <link name="flange"/>
  <joint name="flange_joint" type="fixed">
    <parent link="link_5"/><child link="flange"/>
    <origin xyz="0.02 0 0" rpy="0 0 0"/>
  </joint>
</robot>
