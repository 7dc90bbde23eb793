<?xml version="1.0"?>
<!-- The SCARA of seed 000 as a URDF, as src/repetita/data/robots/scara.urdf but with
     joint 2 (the angle of link 2 relative to link 1) limited to 1.18 rad, for the tests of
     joint limits in learning (tests/cli/test_rc_joint_limits_cli.py). In the
     horizontal x-y plane. Only Izz matters for planar motion; Ixx = Iyy = Izz keep the
     inertia physical (triangle inequality). Springs, motors and the absolute angle of
     link 2 (parallelogram drive) come from the overlay scara.toml. -->
<robot name="scara">
  <link name="base"/>
  <joint name="joint1" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.070 0 0" rpy="0 0 0"/>
      <mass value="0.809"/>
      <inertia ixx="0.0233" ixy="0" ixz="0" iyy="0.0233" iyz="0" izz="0.0233"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.410 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="1.18" effort="100" velocity="100"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.325 0 0" rpy="0 0 0"/>
      <mass value="1.599"/>
      <inertia ixx="0.0871" ixy="0" ixz="0" iyy="0.0871" iyz="0" izz="0.0871"/>
    </inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/>
    <child link="tip"/>
    <origin xyz="0.450 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
