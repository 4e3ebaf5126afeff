<!-- The mural scene: a pan-tilt head with a camera, facing a textured wall.

     worlds/mural.py loads this file and sets, from its options, the wall texture
     file, the wall size (geom "wall"), the camera's field of view (camera "eye")
     and the offscreen image size; the 1-D world deletes the tilt joint and its
     servo. Names the world needs: texture "mural", geom "wall", camera "eye",
     joints "pan" and "tilt", actuators "pan" and "tilt".

     Geometry: the head sits at the origin looking along +x; the wall is a plane
     10 m away facing it, so the camera's narrow field of view (about 5.7 deg for a
     1 m view) sees the wall almost orthographically. Positive pan turns the gaze
     right (towards -y), positive tilt turns it up (+z).

     Speed: no shadows and no multisampling (a frame costs ~0.2 ms instead of ~30 ms
     on software OpenGL); one directional light, no headlight, matte wall, so a
     white texel renders as 255 and a black one as 0. -->
<mujoco model="mural">
  <compiler angle="radian"/>
  <option timestep="0.002" integrator="implicitfast"/>
  <statistic extent="10" center="5 0 0"/>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="200" offheight="200"/>
    <headlight active="0" ambient="0 0 0" diffuse="0 0 0" specular="0 0 0"/>
    <map znear="0.01" zfar="3"/>
  </visual>
  <asset>
    <texture name="mural" type="2d" file="textures/bar.png"/>
    <material name="mural" texture="mural" texrepeat="1 1" texuniform="false" specular="0" shininess="0" reflectance="0"/>
  </asset>
  <worldbody>
    <light name="sun" directional="true" pos="0 0 5" dir="1 0 0" castshadow="false"
           ambient="0.2 0.2 0.2" diffuse="0.8 0.8 0.8" specular="0 0 0"/>
    <!-- Plane axes: local x points right (-y) and local y up (+z), so the normal faces the head. -->
    <geom name="wall" type="plane" pos="10 0 0" xyaxes="0 -1 0 0 0 1" size="1 0.5 0.1" material="mural"
          contype="0" conaffinity="0"/>
    <body name="pan_link">
      <joint name="pan" type="hinge" axis="0 0 -1" range="-0.3 0.3" limited="true"/>
      <inertial pos="0 0 0" mass="0.2" diaginertia="1e-3 1e-3 1e-3"/>
      <body name="tilt_link">
        <joint name="tilt" type="hinge" axis="0 -1 0" range="-0.3 0.3" limited="true"/>
        <inertial pos="0 0 0" mass="0.2" diaginertia="1e-3 1e-3 1e-3"/>
        <geom name="head" type="box" size="0.04 0.05 0.04" pos="-0.06 0 0" rgba="0.3 0.3 0.35 1"
              contype="0" conaffinity="0" mass="0"/>
        <camera name="eye" pos="0 0 0" xyaxes="0 -1 0 0 0 1" fovy="5.72"/>
      </body>
    </body>
  </worldbody>
  <!-- Critically damped position servos: natural frequency 200 rad/s on the
       effective inertia of each axis (2e-3 kg m^2 for pan, 1e-3 for tilt), so a
       step settles to within 1e-6 of its size in 0.1 s (50 physics steps). -->
  <actuator>
    <position name="pan" joint="pan" kp="80" kv="0.8"/>
    <position name="tilt" joint="tilt" kp="40" kv="0.4"/>
  </actuator>
</mujoco>
