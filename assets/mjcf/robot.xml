<!--
  neatnc-mj differential-drive robot: a small indoor base, TurtleBot3-like.
  Frame: the body origin is on the floor under the centre, x ahead, y left, z up.
  Collision filtering (contype / conaffinity bits): 1 = floor, 2 = walls and movers.
    wheels and casters touch only the floor; the chassis touches only walls and movers.
  Geom groups: 2 = robot (the world puts walls and movers in group 1).
  Footprint: every geom lies within 0.10 m of the centre axis (the paper's body radius), the
    wheels too (spheres of 0.033 m at y = +-0.065 m reach 0.098 m), so the chassis is all that can
    touch a wall and a wheel can never sink into one.
  Sensors: the chassis contact sensor, read at every substep. The 8 radar sites (the centre,
    0.13 m up, above the wheels; ray k along heading + k*45 deg) are cast by the simulator once per
    control step with mj_multiRay: rangefinder sensors here would be computed at every substep.
  Motors: velocity servos (kv 0.02 N m s/rad) with a 0.015 N m torque limit (an acceleration
    limit): a full command from rest reaches 90% of v_max in 0.54 s and v_max exactly, with no
    overshoot and the wheels' contact points creeping at under 1.5% of v_max (MuJoCo's soft
    friction; kv 0.05 with no limit slipped at 80% of v_max and overshot by 6%).
    scripts/timestep_study.py and tests/test_world.py show it.
-->
<mujoco model="neatnc_robot">
  <default>
    <default class="robot">
      <geom group="2" contype="0" conaffinity="0"/>
      <site group="2" size="0.005" rgba="1 0.4 0 1"/>
      <default class="wheel">
        <geom type="sphere" size="0.033" mass="0.05" contype="1" conaffinity="0" condim="3"
              friction="1.0 0.005 0.0001" rgba="0.1 0.1 0.1 1"/>
        <joint type="hinge" axis="0 1 0" armature="0.0001"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" childclass="robot">
      <freejoint name="root"/>
      <!-- chassis: radius 0.10 m, 0.02 .. 0.10 m above the floor; the only geom that hits walls -->
      <geom name="chassis" type="cylinder" size="0.10 0.04" pos="0 0 0.06" mass="1.0"
            contype="0" conaffinity="2" condim="3" friction="0.5 0.005 0.0001" rgba="0.15 0.45 0.85 1"/>
      <!-- battery pack, low and behind the axle: the centre of mass sits over the rear caster side -->
      <geom name="battery" type="box" size="0.025 0.06 0.01" pos="-0.05 0 0.03" mass="0.5" rgba="0.2 0.2 0.2 1"/>
      <!-- front and rear casters: frictionless balls (priority 1 makes their condim 1 win over the floor's); the front one rides 3 mm up and only catches a forward pitch -->
      <geom name="caster_front" type="sphere" size="0.02" pos="0.075 0 0.023" mass="0.01" contype="1"
            conaffinity="0" condim="1" priority="1" rgba="0.5 0.5 0.5 1"/>
      <geom name="caster_rear" type="sphere" size="0.02" pos="-0.075 0 0.02" mass="0.01" contype="1"
            conaffinity="0" condim="1" priority="1" rgba="0.5 0.5 0.5 1"/>
      <!-- heading marker -->
      <geom name="nose" type="box" size="0.03 0.01 0.002" pos="0.06 0 0.101" mass="0.001" rgba="1 1 1 1"/>
      <site name="ray0" pos="0 0 0.13" zaxis="1 0 0"/>
      <site name="ray1" pos="0 0 0.13" zaxis="1 1 0"/>
      <site name="ray2" pos="0 0 0.13" zaxis="0 1 0"/>
      <site name="ray3" pos="0 0 0.13" zaxis="-1 1 0"/>
      <site name="ray4" pos="0 0 0.13" zaxis="-1 0 0"/>
      <site name="ray5" pos="0 0 0.13" zaxis="-1 -1 0"/>
      <site name="ray6" pos="0 0 0.13" zaxis="0 -1 0"/>
      <site name="ray7" pos="0 0 0.13" zaxis="1 -1 0"/>
      <camera name="follow" mode="trackcom" pos="0 -1.2 1.0" xyaxes="1 0 0 0 0.6 0.8"/>
      <body name="left_wheel" pos="0 0.065 0.033">
        <joint name="left_wheel" class="wheel"/>
        <geom name="left_wheel" class="wheel"/>
      </body>
      <body name="right_wheel" pos="0 -0.065 0.033">
        <joint name="right_wheel" class="wheel"/>
        <geom name="right_wheel" class="wheel"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <velocity name="left" joint="left_wheel" kv="0.02" ctrlrange="-15 15" forcerange="-0.015 0.015"/>
    <velocity name="right" joint="right_wheel" kv="0.02" ctrlrange="-15 15" forcerange="-0.015 0.015"/>
  </actuator>

  <sensor>
    <!-- contacts of the chassis (with walls and movers: nothing else can touch it) -->
    <contact name="hit" geom1="chassis" num="1" data="found"/>
  </sensor>
</mujoco>
