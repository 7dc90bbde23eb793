<!-- The 3R arm of seed 002 (data 28: three 0.5 m, 10 kg links, 0.2083 kg m² about
     the joint axis) on a turntable: a base yaw joint about z, then three pitch joints
     about −y, so that the 3R arm moves in the vertical plane that the turntable turns.
     Each link is a rod along its x axis; 0.0125 kg m² about the rod's own axis (a 50 mm
     radius) keeps the yaw inertia positive when the links line up with the yaw axis.
     Gravity is off, as in the seed's horizontal plane: the law of eq. 18 has no gravity
     term. The tip is the end of link 3. -->
<mujoco model="turntable3r">
  <compiler angle="radian"/>
  <option gravity="0 0 0"/>
  <worldbody>
    <body name="turntable">
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="5.0" diaginertia="0.05 0.05 0.05"/>
      <body name="link1">
        <joint name="pitch1" type="hinge" axis="0 -1 0"/>
        <inertial pos="0.25 0 0" mass="10.0" diaginertia="0.0125 0.2083 0.2083"/>
        <body name="link2" pos="0.5 0 0">
          <joint name="pitch2" type="hinge" axis="0 -1 0"/>
          <inertial pos="0.25 0 0" mass="10.0" diaginertia="0.0125 0.2083 0.2083"/>
          <body name="link3" pos="0.5 0 0">
            <joint name="pitch3" type="hinge" axis="0 -1 0"/>
            <inertial pos="0.25 0 0" mass="10.0" diaginertia="0.0125 0.2083 0.2083"/>
            <body name="tip" pos="0.5 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
