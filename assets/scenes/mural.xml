<mujoco model="mural">
  <compiler angle="radian"/>
  <option timestep="0.002" integrator="implicitfast"/>
  <statistic extent="10" center="5 0 0"/>
  <visual>
    <global offwidth="200" offheight="200"/>
    <quality shadowsize="0" offsamples="0"/>
    <headlight ambient="0 0 0" diffuse="0 0 0" specular="0 0 0" active="0"/>
    <map znear="0.01" zfar="3"/>
  </visual>
  <asset>
    <texture name="mural" type="2d" file="../textures/bar.png"/>
    <material name="mural" texture="mural" texrepeat="1 1" specular="0" shininess="0" reflectance="0"/>
  </asset>
  <worldbody>
    <light name="sun" directional="true" castshadow="false" pos="0 0 5" dir="1 0 0" ambient="0.2 0.2 0.2" diffuse="0.8 0.8 0.8" specular="0 0 0"/>
    <geom name="wall" type="plane" contype="0" conaffinity="0" size="1 0.5 0.1" material="mural" pos="10 0 0" xyaxes="0 -1 0 0 0 1"/>
    <body name="pan_link">
      <joint name="pan" type="hinge" axis="0 0 -1" limited="true" range="-0.3 0.3"/>
      <inertial pos="0 0 0" mass="0.2" diaginertia="0.001 0.001 0.001"/>
      <body name="tilt_link">
        <joint name="tilt" type="hinge" axis="0 -1 0" limited="true" range="-0.3 0.3"/>
        <inertial pos="0 0 0" mass="0.2" diaginertia="0.001 0.001 0.001"/>
        <geom name="head" type="box" contype="0" conaffinity="0" size="0.04 0.05 0.04" mass="0" pos="-0.06 0 0" rgba="0.3 0.3 0.35 1"/>
        <camera name="eye" fovy="5.72" pos="0 0 0" xyaxes="0 -1 0 0 0 1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="pan" joint="pan" kp="80" kv="0.8"/>
    <position name="tilt" joint="tilt" kp="40" kv="0.4"/>
  </actuator>
</mujoco>
