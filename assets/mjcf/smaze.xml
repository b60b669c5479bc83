<mujoco model="neatnc_smaze">
  <compiler angle="radian"/>

  <option timestep="0.01" integrator="implicitfast"/>

  <visual>
    <global offwidth="1280" offheight="960"/>
    <headlight ambient="0.25 0.25 0.25" diffuse="0.3 0.3 0.3"/>
  </visual>

  <default>
    <default class="robot/main">
      <default class="robot/robot">
        <geom contype="0" conaffinity="0" group="2"/>
        <site group="2" rgba="1 0.4 0 1"/>
        <default class="robot/wheel">
          <joint armature="0.0001" axis="0 1 0"/>
          <geom size="0.033 0 0" contype="1" rgba="0.1 0.1 0.1 1"/>
        </default>
      </default>
    </default>
  </default>

  <asset>
    <texture type="2d" colorspace="auto" name="grid" builtin="checker" rgb1="0.92 0.92 0.9" rgb2="0.85 0.85 0.83" width="64" height="64"/>
    <material name="floor" texture="grid" texrepeat="8 6"/>
    <material name="wall" rgba="0.35 0.3 0.28 1"/>
    <material name="mover" rgba="0.85 0.15 0.15 1"/>
  </asset>

  <worldbody>
    <geom name="floor" size="4 3 0.05" pos="4 3 0" type="plane" contype="0" material="floor"/>
    <geom name="wall0" size="4 0.1 0.15" pos="3.9 5.9 0.15" type="box" contype="2" conaffinity="0" group="1" material="wall"/>
    <geom name="wall1" size="4 0.1 0.15" pos="3.9 0.1 0.15" type="box" contype="2" conaffinity="0" group="1" material="wall"/>
    <geom name="wall2" size="0.1 3 0.15" pos="0.1 3.1 0.15" type="box" contype="2" conaffinity="0" group="1" material="wall"/>
    <geom name="wall3" size="0.1 3 0.15" pos="7.9 3.1 0.15" type="box" contype="2" conaffinity="0" group="1" material="wall"/>
    <geom name="wall4" size="2.6 0.1 0.15" pos="2.6 3.8 0.15" type="box" contype="2" conaffinity="0" group="1" material="wall"/>
    <geom name="wall5" size="2.6 0.1 0.15" pos="5.2 1.8 0.15" type="box" contype="2" conaffinity="0" group="1" material="wall"/>
    <geom name="goal" size="0.2 0.002" pos="7.2 0.95 0.003" type="cylinder" contype="0" conaffinity="0" group="3" rgba="0.1 0.75 0.2 0.9"/>
    <geom name="see_zone" size="2.9 0.75 0.0005" pos="4.9 0.95 0.0006" type="box" contype="0" conaffinity="0" group="3" rgba="1 0.85 0.2 0.25"/>
    <camera name="top" pos="4 3 7.9669"/>
    <light name="sun" castshadow="false" pos="4 3 10" diffuse="0.4 0.4 0.4"/>
    <light name="fill" castshadow="false" pos="4 -2 6" dir="0 0.447214 -0.894427" diffuse="0.2 0.2 0.2"/>
    <frame pos="0.8 5 0">
      <body name="robot/base" childclass="robot/robot">
        <joint name="robot/root" type="free"/>
        <geom name="robot/chassis" size="0.1 0.04" pos="0 0 0.06" type="cylinder" conaffinity="2" friction="0.5" rgba="0.15 0.45 0.85 1" mass="1"/>
        <geom name="robot/battery" size="0.025 0.06 0.01" pos="-0.05 0 0.03" type="box" rgba="0.2 0.2 0.2 1" mass="0.5"/>
        <geom name="robot/caster_front" size="0.02" pos="0.075 0 0.023" contype="1" condim="1" priority="1" mass="0.01"/>
        <geom name="robot/caster_rear" size="0.02" pos="-0.075 0 0.02" contype="1" condim="1" priority="1" mass="0.01"/>
        <geom name="robot/nose" size="0.03 0.01 0.002" pos="0.06 0 0.101" type="box" rgba="1 1 1 1" mass="0.001"/>
        <site name="robot/ray0" pos="0 0 0.13" quat="0.707107 0 0.707107 0"/>
        <site name="robot/ray1" pos="0 0 0.13" quat="0.707107 -0.5 0.5 0"/>
        <site name="robot/ray2" pos="0 0 0.13" quat="0.707107 -0.707107 0 0"/>
        <site name="robot/ray3" pos="0 0 0.13" quat="0.707107 -0.5 -0.5 0"/>
        <site name="robot/ray4" pos="0 0 0.13" quat="0.707107 0 -0.707107 0"/>
        <site name="robot/ray5" pos="0 0 0.13" quat="0.707107 0.5 -0.5 0"/>
        <site name="robot/ray6" pos="0 0 0.13" quat="0.707107 0.707107 0 0"/>
        <site name="robot/ray7" pos="0 0 0.13" quat="0.707107 0.5 0.5 0"/>
        <camera name="robot/follow" quat="0.894427 0.447214 0 0" pos="0 -1.2 1" mode="trackcom"/>
        <body name="robot/left_wheel" pos="0 0.065 0.033">
          <joint name="robot/left_wheel" class="robot/wheel"/>
          <geom name="robot/left_wheel" class="robot/wheel" mass="0.05"/>
        </body>
        <body name="robot/right_wheel" pos="0 -0.065 0.033">
          <joint name="robot/right_wheel" class="robot/wheel"/>
          <geom name="robot/right_wheel" class="robot/wheel" mass="0.05"/>
        </body>
      </body>
    </frame>
  </worldbody>

  <actuator>
    <general name="robot/left" joint="robot/left_wheel" ctrlrange="-15 15" forcerange="-0.015 0.015" input="vel" biastype="affine" gainprm="0.02" biasprm="0 0 -0.02"/>
    <general name="robot/right" joint="robot/right_wheel" ctrlrange="-15 15" forcerange="-0.015 0.015" input="vel" biastype="affine" gainprm="0.02" biasprm="0 0 -0.02"/>
  </actuator>

  <sensor>
    <contact geom1="robot/chassis" name="robot/hit"/>
  </sensor>
</mujoco>
