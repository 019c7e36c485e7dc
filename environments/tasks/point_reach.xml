<mujoco model="point_reach">
  <!-- A point mass on a table pushed by two motors: the smallest model with its own XML. -->
  <option timestep="0.02"/>
  <visual>
    <global offwidth="640" offheight="480"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".1 .2 .3" rgb2=".2 .3 .4" width="300" height="300"/>
    <material name="grid" texture="grid" texrepeat="4 4" reflectance=".2"/>
  </asset>
  <worldbody>
    <light pos="0 0 2"/>
    <camera name="top" pos="0 0 1.2" quat="1 0 0 0"/>
    <geom name="floor" type="plane" size=".4 .4 .1" material="grid"/>
    <geom name="target" type="sphere" size=".03" pos="0 0 .01" rgba=".9 .2 .2 .6" contype="0" conaffinity="0"/>
    <body name="point" pos="0 0 .02">
      <joint name="x" type="slide" axis="1 0 0" range="-.3 .3" limited="true" damping="1"/>
      <joint name="y" type="slide" axis="0 1 0" range="-.3 .3" limited="true" damping="1"/>
      <geom name="point" type="sphere" size=".02" rgba=".2 .8 .2 1" mass=".3"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="x" joint="x" gear=".1" ctrlrange="-1 1" ctrllimited="true"/>
    <motor name="y" joint="y" gear=".1" ctrlrange="-1 1" ctrllimited="true"/>
  </actuator>
</mujoco>
