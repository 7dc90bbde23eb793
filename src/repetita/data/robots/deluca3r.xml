<!-- The 3R arm of seed 002, data (28), as MJCF (see deluca3r.urdf). -->
<mujoco model="deluca3r">
  <option gravity="0 0 0"/>
  <worldbody>
    <body name="link1">
      <joint name="joint1" type="hinge" axis="0 0 1"/>
      <inertial pos="0.25 0 0" mass="10.0" diaginertia="0.2083 0.2083 0.2083"/>
      <body name="link2" pos="0.5 0 0">
        <joint name="joint2" type="hinge" axis="0 0 1"/>
        <inertial pos="0.25 0 0" mass="10.0" diaginertia="0.2083 0.2083 0.2083"/>
        <body name="link3" pos="0.5 0 0">
          <joint name="joint3" type="hinge" axis="0 0 1"/>
          <inertial pos="0.25 0 0" mass="10.0" diaginertia="0.2083 0.2083 0.2083"/>
          <site name="tip" pos="0.5 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
