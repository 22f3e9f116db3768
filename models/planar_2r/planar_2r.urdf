<?xml version="1.0"?>
<!-- Two links in a vertical plane, both joints about y: uniform bars 0.5 m (2 kg) and
     0.4 m (1.5 kg), 50 mm square section; inertias of solid boxes (m (b² + c²) / 12). -->
<robot name="planar_2r">
  <material name="blue"><color rgba="0.20 0.40 0.80 1"/></material>
  <material name="orange"><color rgba="0.95 0.55 0.15 1"/></material>
  <material name="grey"><color rgba="0.50 0.50 0.50 1"/></material>
  <link name="base">
    <visual><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><box size="0.12 0.12 0.1"/></geometry><material name="grey"/></visual>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3.1416" upper="3.1416" effort="50" velocity="5"/>
  </joint>
  <link name="upper">
    <visual><origin xyz="0.25 0 0" rpy="0 0 0"/><geometry><box size="0.5 0.05 0.05"/></geometry><material name="blue"/></visual>
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.000833333" iyy="0.0420833" izz="0.0420833" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="lower"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" effort="30" velocity="6"/>
  </joint>
  <link name="lower">
    <visual><origin xyz="0.2 0 0" rpy="0 0 0"/><geometry><box size="0.4 0.05 0.05"/></geometry><material name="orange"/></visual>
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.000625" iyy="0.0203125" izz="0.0203125" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
</robot>
