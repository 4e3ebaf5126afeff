<!-- reach: a two-link planar arm in the horizontal plane that brings its fingertip to a target.

Lengths in metres, angles in degrees. The arm turns about the z axis at the origin;
both hinges are driven by position actuators whose commands (the joint angles the
arm is asked to hold) the world changes in steps. The target is a mocap body the
world moves in the plane. Shadows and multisampling are off so a frame renders in
well under a millisecond on a CPU. -->
<mujoco model="reach">
  <compiler angle="degree"/>
  <option timestep="0.01" integrator="implicitfast">
    <flag contact="disable" gravity="disable"/>
  </option>

  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <headlight ambient=".4 .4 .4" diffuse=".6 .6 .6" specular="0 0 0"/>
    <map znear=".01"/>
  </visual>

  <asset>
    <texture name="reach_floor" type="2d" builtin="checker" rgb1=".15 .2 .25" rgb2=".2 .25 .3" width="64" height="64"/>
    <material name="reach_floor" texture="reach_floor" texrepeat="6 6"/>
    <material name="link" rgba=".75 .55 .3 1"/>
    <material name="fingertip" rgba=".9 .4 .2 1"/>
    <material name="base" rgba=".3 .5 .7 1"/>
    <material name="target" rgba=".2 .8 .3 .8"/>
  </asset>

  <default>
    <joint type="hinge" axis="0 0 1" damping="0.002" armature="0.001" limited="true"/>
    <geom contype="0" conaffinity="0"/>
    <position kp="3" dampratio="1" ctrllimited="true"/>
  </default>

  <worldbody>
    <light name="top" pos="0 0 1" dir="0 0 -1" directional="true" castshadow="false"/>
    <camera name="top" pos="0 0 .75" quat="1 0 0 0" fovy="45"/>
    <!-- A plane's third size is its rendering grid spacing: a fine grid (.01) costs ~0.3 ms a frame. -->
    <geom name="floor" type="plane" size=".3 .3 .1" material="reach_floor"/>
    <geom name="base" type="cylinder" fromto="0 0 0 0 0 .02" size=".015" material="base"/>

    <body name="upper_arm" pos="0 0 .01">
      <joint name="shoulder" range="-180 180"/>
      <geom name="upper_arm" type="capsule" fromto="0 0 0 .12 0 0" size=".01" material="link"/>
      <body name="forearm" pos=".12 0 0">
        <joint name="elbow" range="-160 160"/>
        <geom name="forearm" type="capsule" fromto="0 0 0 .12 0 0" size=".01" material="link"/>
        <site name="fingertip" pos=".12 0 0" type="sphere" size=".012" material="fingertip"/>
      </body>
    </body>

    <body name="target" mocap="true" pos=".15 0 .01">
      <geom name="target" type="cylinder" size=".04 .002" material="target"/>
    </body>
  </worldbody>

  <actuator>
    <position name="shoulder" joint="shoulder" ctrlrange="-180 180"/>
    <position name="elbow" joint="elbow" ctrlrange="-160 160"/>
  </actuator>
</mujoco>
