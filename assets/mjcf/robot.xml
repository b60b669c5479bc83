<!--
  neatnc-mj differential-drive robot: a small indoor base, TurtleBot3-like.
  Frame: the body origin is on the floor under the centre, x ahead, y left, z up.
  Collision filtering (contype / conaffinity bits): 1 = floor, 2 = walls and movers.
    wheels and casters touch only the floor; the chassis touches only walls and movers.
  Geom groups: 2 = robot (the world puts walls and movers in group 1).
  Sensors: 8 rangefinders at the centre, 0.13 m up (above the wheels), ray k along heading + k*45 deg.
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
      <body name="left_wheel" pos="0 0.08 0.033">
        <joint name="left_wheel" class="wheel"/>
        <geom name="left_wheel" class="wheel"/>
      </body>
      <body name="right_wheel" pos="0 -0.08 0.033">
        <joint name="right_wheel" class="wheel"/>
        <geom name="right_wheel" class="wheel"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <velocity name="left" joint="left_wheel" kv="0.05" ctrlrange="-15 15" forcerange="-1.5 1.5"/>
    <velocity name="right" joint="right_wheel" kv="0.05" ctrlrange="-15 15" forcerange="-1.5 1.5"/>
  </actuator>

  <sensor>
    <rangefinder name="ray0" site="ray0"/>
    <rangefinder name="ray1" site="ray1"/>
    <rangefinder name="ray2" site="ray2"/>
    <rangefinder name="ray3" site="ray3"/>
    <rangefinder name="ray4" site="ray4"/>
    <rangefinder name="ray5" site="ray5"/>
    <rangefinder name="ray6" site="ray6"/>
    <rangefinder name="ray7" site="ray7"/>
    <!-- contacts of the chassis (with walls and movers: nothing else can touch it) -->
    <contact name="hit" geom1="chassis" num="1" data="found"/>
  </sensor>
</mujoco>
