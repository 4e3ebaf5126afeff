<mujoco model="reach">
  <compiler angle="radian"/>
  <option timestep="0.01" integrator="implicitfast">
    <flag contact="disable" gravity="disable"/>
  </option>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6" specular="0 0 0"/>
    <map znear="0.01"/>
  </visual>
  <asset>
    <texture name="floor" type="2d" builtin="checker" rgb1="0.15 0.2 0.25" rgb2="0.2 0.25 0.3" width="64" height="64"/>
    <material name="floor" texture="floor" texrepeat="6 6"/>
    <material name="arm_link" rgba="0.75 0.55 0.3 1"/>
    <material name="arm_base" rgba="0.3 0.5 0.7 1"/>
    <material name="arm_tip" rgba="0.9 0.4 0.2 1"/>
    <material name="target" rgba="0.2 0.8 0.3 0.8"/>
  </asset>
  <worldbody>
    <light name="top" directional="true" castshadow="false" pos="0 0 1" dir="0 0 -1"/>
    <camera name="top" fovy="45" pos="0 0 0.75" quat="1 0 0 0"/>
    <geom name="floor" type="plane" contype="0" conaffinity="0" size="0.3 0.3 0.1" material="floor"/>
    <geom name="base" type="cylinder" contype="0" conaffinity="0" size="0.015" material="arm_base" fromto="0 0 0 0 0 0.02"/>
    <body name="upper_arm" pos="0 0 0.01">
      <joint name="shoulder" type="hinge" axis="0 0 1" limited="true" range="-3.14159265359 3.14159265359" armature="0.001" damping="0.002"/>
      <geom name="upper_arm" type="capsule" contype="0" conaffinity="0" size="0.01" material="arm_link" fromto="0 0 0 0.12 0 0"/>
      <body name="forearm" pos="0.12 0 0">
        <joint name="elbow" type="hinge" axis="0 0 1" limited="true" range="-2.79252680319 2.79252680319" armature="0.001" damping="0.002"/>
        <geom name="forearm" type="capsule" contype="0" conaffinity="0" size="0.01" material="arm_link" fromto="0 0 0 0.12 0 0"/>
        <site name="fingertip" type="sphere" pos="0.12 0 0" material="arm_tip" size="0.012"/>
      </body>
    </body>
    <body name="target" pos="0.15 0 0.01" mocap="true">
      <geom name="target" type="cylinder" contype="0" conaffinity="0" size="0.04 0.002" material="target"/>
    </body>
  </worldbody>
  <actuator>
    <position name="shoulder" ctrlrange="-3.14159265359 3.14159265359" ctrllimited="true" joint="shoulder" kp="3" dampratio="1"/>
    <position name="elbow" ctrlrange="-2.79252680319 2.79252680319" ctrllimited="true" joint="elbow" kp="3" dampratio="1"/>
  </actuator>
</mujoco>
