<!-- The SCARA of seed 000, Table 1, as MJCF (see scara.urdf). -->
<mujoco model="scara">
  <option gravity="0 0 0"/>
  <worldbody>
    <body name="link1">
      <joint name="joint1" type="hinge" axis="0 0 1"/>
      <inertial pos="0.070 0 0" mass="0.809" diaginertia="0.0233 0.0233 0.0233"/>
      <body name="link2" pos="0.410 0 0">
        <joint name="joint2" type="hinge" axis="0 0 1"/>
        <inertial pos="0.325 0 0" mass="1.599" diaginertia="0.0871 0.0871 0.0871"/>
        <site name="tip" pos="0.450 0 0"/>
      </body>
    </body>
  </worldbody>
</mujoco>
