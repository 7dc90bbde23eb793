<?xml version="1.0"?>
<!-- The 3R arm of seed 002, data (28), as a URDF: three continuous joints about z in a
     horizontal plane; Ixx = Iyy = Izz as in scara.urdf. Absolute angles come from deluca3r.toml. -->
<robot name="deluca3r">
  <link name="base"/>
  <joint name="joint1" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="10.0"/>
      <inertia ixx="0.2083" ixy="0" ixz="0" iyy="0.2083" iyz="0" izz="0.2083"/>
    </inertial>
  </link>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="10.0"/>
      <inertia ixx="0.2083" ixy="0" ixz="0" iyy="0.2083" iyz="0" izz="0.2083"/>
    </inertial>
  </link>
  <joint name="joint3" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="10.0"/>
      <inertia ixx="0.2083" ixy="0" ixz="0" iyy="0.2083" iyz="0" izz="0.2083"/>
    </inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="link3"/>
    <child link="tip"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
