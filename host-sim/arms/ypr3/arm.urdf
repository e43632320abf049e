<?xml version="1.0"?>
<!-- Yaw, pitch, roll: the roll rotor rides on the pitch link, so its gyroscopic coupling with the yaw link depends on the pitch angle. -->
<robot name="ypr3">
  <link name="base"/>
  <link name="yaw_link">
    <inertial>
      <origin xyz="0 0.02 0.1" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.03" iyz="0.002" izz="0.01"/>
    </inertial>
  </link>
  <joint name="yaw" type="revolute">
    <parent link="base"/>
    <child link="yaw_link"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="3.0"/>
  </joint>
  <link name="pitch_link">
    <inertial>
      <origin xyz="0.2 0 0.01" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.03" iyz="0.002" izz="0.01"/>
    </inertial>
  </link>
  <joint name="pitch" type="revolute">
    <parent link="yaw_link"/>
    <child link="pitch_link"/>
    <origin xyz="0 0.05 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="3.0"/>
  </joint>
  <link name="roll_link">
    <inertial>
      <origin xyz="0.1 0.03 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.03" iyz="0.002" izz="0.01"/>
    </inertial>
  </link>
  <joint name="roll" type="revolute">
    <parent link="pitch_link"/>
    <child link="roll_link"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="3.0"/>
  </joint>
</robot>
