<?xml version="1.0"?>
<!-- One rigid body about a fixed vertical axis: the closed forms of MATH.md §8.
     Moment of inertia about the axis: 2 kg · (0.3 m)² + 0.521 kg·m² = 0.701 kg·m²,
     the value the peaks reported by Negrean, Kacso and Cristea (2015) imply. -->
<robot name="pendulum">
  <link name="base"/>
  <joint name="joint" type="continuous">
    <parent link="base"/>
    <child link="arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="arm">
    <inertial>
      <origin xyz="0.3 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.3" iyy="0.3" izz="0.521" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
</robot>
