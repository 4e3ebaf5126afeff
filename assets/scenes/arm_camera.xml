<mujoco model="arm_camera">
  <compiler angle="radian"/>
  <option timestep="0.01" integrator="implicitfast">
    <flag contact="disable" gravity="disable"/>
  </option>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <headlight ambient="0.5 0.5 0.5" diffuse="0.4 0.4 0.4" specular="0 0 0"/>
    <map znear="0.01"/>
  </visual>
  <asset>
    <material name="grey" specular="0" shininess="0" reflectance="0" rgba="0.45 0.45 0.45 1"/>
    <texture name="wall" type="2d" builtin="checker" rgb1="0.95 0.95 0.92" rgb2="0.8 0.82 0.85" width="64" height="64"/>
    <material name="wall" texture="wall" texrepeat="12 10" specular="0" shininess="0" reflectance="0"/>
    <material name="arm_link" rgba="0.75 0.55 0.3 1"/>
    <material name="arm_base" rgba="0.3 0.5 0.7 1"/>
    <material name="arm_tip" rgba="0.1 0.1 0.3 1"/>
    <material name="target" specular="0" shininess="0" reflectance="0" rgba="0.02 0.02 0.02 1"/>
  </asset>
  <worldbody>
    <light name="top" directional="true" castshadow="false" pos="0 0 2" dir="0 0 -1" diffuse="0.4 0.4 0.4"/>
    <camera name="overview" fovy="60" pos="-0.55 0 1.15" xyaxes="0 -1 0 0.7 0 0.95"/>
    <geom name="floor" type="plane" contype="0" conaffinity="0" size="1 1 0.25" material="grey"/>
    <geom name="wall" type="box" contype="0" conaffinity="0" size="0.02 0.8 0.5" material="wall" pos="0.62 0 0.5"/>
    <geom name="wall_left" type="box" contype="0" conaffinity="0" size="0.6 0.02 0.5" material="grey" pos="0 0.82 0.5"/>
    <geom name="wall_right" type="box" contype="0" conaffinity="0" size="0.6 0.02 0.5" material="grey" pos="0 -0.82 0.5"/>
    <geom name="wall_back" type="box" contype="0" conaffinity="0" size="0.02 0.8 0.5" material="grey" pos="-0.62 0 0.5"/>
    <geom name="base" type="cylinder" contype="0" conaffinity="0" size="0.015" material="arm_base" fromto="0 0 0 0 0 0.49"/>
    <body name="upper_arm" pos="0 0 0.5">
      <joint name="shoulder" type="hinge" axis="0 0 1" limited="true" range="-1.0471975512 1.0471975512" armature="0.001" damping="0.002"/>
      <geom name="upper_arm" type="capsule" contype="0" conaffinity="0" size="0.01" material="arm_link" fromto="0 0 0 0.12 0 0"/>
      <body name="forearm" pos="0.12 0 0">
        <joint name="elbow" type="hinge" axis="0 0 1" limited="true" range="-1.0471975512 1.0471975512" armature="0.001" damping="0.002"/>
        <geom name="forearm" type="capsule" contype="0" conaffinity="0" size="0.01" material="arm_link" fromto="0 0 0 0.12 0 0"/>
        <site name="fingertip" type="sphere" pos="0.12 0 0" material="arm_tip" size="0.012"/>
        <camera name="eye" fovy="60" pos="0.125 0 0" xyaxes="0 -1 0 0 0 1"/>
      </body>
    </body>
    <body name="target" pos="0.595 0 0.5" mocap="true">
      <geom name="patch" type="box" contype="0" conaffinity="0" size="0.005 0.1 0.1" material="target"/>
    </body>
  </worldbody>
  <actuator>
    <position name="shoulder" ctrlrange="-1.0471975512 1.0471975512" ctrllimited="true" joint="shoulder" kp="3" dampratio="1"/>
    <position name="elbow" ctrlrange="-1.0471975512 1.0471975512" ctrllimited="true" joint="elbow" kp="3" dampratio="1"/>
  </actuator>
</mujoco>
