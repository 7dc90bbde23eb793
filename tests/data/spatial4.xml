<!-- A 4-joint spatial test arm: a hinge about a skew axis, a slide, a jointless body
     that must be merged into its parent, rotated body and inertial frames, full
     inertias, and a site as the tip. Gravity is tilted so that every axis sees it. -->
<mujoco model="spatial4">
  <compiler angle="radian"/>
  <option gravity="1.2 -0.7 -9.5"/>
  <worldbody>
    <body name="b1" pos="0.05 -0.02 0.3" quat="0.9 0.1 0.3 -0.2">
      <joint name="hinge_skew" type="hinge" axis="0.3 0.5 0.8"/>
      <inertial pos="0.02 0.1 0.05" mass="2.1" fullinertia="0.031 0.027 0.018 0.002 -0.003 0.001"/>
      <body name="b2" pos="0.1 0.25 0.05" quat="0.7 -0.3 0.5 0.4">
        <joint name="slide" type="slide" axis="1 1 0"/>
        <inertial pos="0.05 0 0.02" mass="1.3" quat="0.8 0.2 -0.4 0.3" diaginertia="0.011 0.009 0.004"/>
        <body name="b2_cap" pos="0.15 0.02 0.0">
          <inertial pos="0.01 0 0" mass="0.5" diaginertia="0.001 0.002 0.0025"/>
        </body>
        <body name="b3" pos="0.2 0 0.1" quat="0.6 0.6 0.2 0.4">
          <joint name="hinge_x" type="hinge" axis="1 0 0"/>
          <inertial pos="0 0.08 0.01" mass="0.9" fullinertia="0.006 0.004 0.005 0.0005 0.0002 -0.0004"/>
          <body name="b4" pos="0 0.18 0">
            <joint name="hinge_y" type="hinge" axis="0 1 0"/>
            <inertial pos="0.03 0.02 -0.04" mass="0.4" diaginertia="0.0012 0.0009 0.0007"/>
            <site name="tool" pos="0.05 0.1 -0.02" quat="0.9 0 0.43589 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
