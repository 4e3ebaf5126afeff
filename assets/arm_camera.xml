<!-- arm_camera: the reach arm, raised to 0.5 m, carrying a camera at its fingertip that
looks along the forearm at a textured wall with a marked (black) patch.

Lengths in metres, angles in degrees. The wall's face is the plane x = 0.6 m; the patch
is a mocap body the world slides along it at the camera's height. Grey side walls, back
wall and floor fill every other direction the camera can turn to. Shadows and
multisampling are off: the fingertip camera renders every step. -->
<mujoco model="arm_camera">
  <compiler angle="degree"/>
  <option timestep="0.01" integrator="implicitfast">
    <flag contact="disable" gravity="disable"/>
  </option>

  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <headlight ambient=".5 .5 .5" diffuse=".4 .4 .4" specular="0 0 0"/>
    <map znear=".01"/>
  </visual>

  <asset>
    <texture name="arm_camera_wall" type="2d" builtin="checker" rgb1=".95 .95 .92" rgb2=".8 .82 .85" width="64" height="64"/>
    <material name="arm_camera_wall" texture="arm_camera_wall" texrepeat="12 10" specular="0" shininess="0"/>
    <material name="arm_camera_grey" rgba=".45 .45 .45 1" specular="0" shininess="0"/>
    <material name="arm_camera_patch" rgba=".02 .02 .02 1" specular="0" shininess="0"/>
    <material name="link" rgba=".75 .55 .3 1"/>
    <material name="lens" rgba=".1 .1 .3 1"/>
    <material name="base" rgba=".3 .5 .7 1"/>
  </asset>

  <default>
    <joint type="hinge" axis="0 0 1" damping="0.002" armature="0.001" limited="true"/>
    <geom contype="0" conaffinity="0"/>
    <position kp="3" dampratio="1" ctrllimited="true"/>
  </default>

  <worldbody>
    <light name="top" pos="0 0 2" dir="0 0 -1" directional="true" castshadow="false" diffuse=".4 .4 .4"/>
    <camera name="overview" pos="-.55 0 1.15" xyaxes="0 -1 0 .7 0 .95" fovy="60"/>
    <!-- A plane's third size is its rendering grid spacing: a fine grid (.01) costs ~0.3 ms a frame. -->
    <geom name="floor" type="plane" size="1 1 .25" material="arm_camera_grey"/>
    <geom name="wall" type="box" pos=".62 0 .5" size=".02 .8 .5" material="arm_camera_wall"/>
    <geom name="wall_left" type="box" pos="0 .82 .5" size=".6 .02 .5" material="arm_camera_grey"/>
    <geom name="wall_right" type="box" pos="0 -.82 .5" size=".6 .02 .5" material="arm_camera_grey"/>
    <geom name="wall_back" type="box" pos="-.62 0 .5" size=".02 .8 .5" material="arm_camera_grey"/>
    <geom name="post" type="cylinder" fromto="0 0 0 0 0 .49" size=".015" material="base"/>

    <body name="upper_arm" pos="0 0 .5">
      <joint name="shoulder" range="-60 60"/>
      <geom name="upper_arm" type="capsule" fromto="0 0 0 .12 0 0" size=".01" material="link"/>
      <body name="forearm" pos=".12 0 0">
        <joint name="elbow" range="-60 60"/>
        <geom name="forearm" type="capsule" fromto="0 0 0 .12 0 0" size=".01" material="link"/>
        <site name="fingertip" pos=".12 0 0" type="sphere" size=".012" material="lens"/>
        <!-- MuJoCo cameras look along their -z axis: this one looks along the forearm (+x), up is +z. -->
        <camera name="eye" pos=".125 0 0" xyaxes="0 -1 0 0 0 1" fovy="60"/>
      </body>
    </body>

    <body name="target" mocap="true" pos=".595 0 .5">
      <geom name="patch" type="box" size=".005 .1 .1" material="arm_camera_patch"/>
    </body>
  </worldbody>

  <actuator>
    <position name="shoulder" joint="shoulder" ctrlrange="-60 60"/>
    <position name="elbow" joint="elbow" ctrlrange="-60 60"/>
  </actuator>
</mujoco>
