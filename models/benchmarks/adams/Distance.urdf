<?xml version="1.0"?>
<!-- ADAMS test_Distance_Case01.adm (Project Chrono data/testing/joints, BSD-3-Clause), translated:
     PART/02 (1 kg, IP 0.04 0.1 0.1 about its CM marker 0201 at QP 0 2 0, world axes) held by
     GCON/1, FUNCTION = DM(0202, 0102) − 2: the pendulum marker 0202 (at the CM) stays 2 m from the
     ground marker 0102 (the origin). The pendulum is a free body (floating joint; link frame = CM
     marker 0201) and the constraint a distance loop of length 2 between the two markers. -->
<robot name="adams_distance">
  <link name="ground">
    <visual><geometry><sphere radius="0.05"/></geometry></visual>
  </link>
  <link name="pendulum">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
    <!-- GRAPHICS/0201: box 4 × 0.2 × 0.2 along world x, centred on the CM. -->
    <visual><geometry><box size="4 0.2 0.2"/></geometry></visual>
  </link>
  <joint name="pendulum_free" type="floating">
    <parent link="ground"/><child link="pendulum"/>
    <origin xyz="0 2 0"/>
  </joint>
  <loop name="distance" type="distance">
    <predecessor link="ground"><origin xyz="0 0 0"/></predecessor>   <!-- marker 0102 -->
    <successor link="pendulum"><origin xyz="0 0 0"/></successor>     <!-- marker 0202 -->
    <length value="2"/>
  </loop>
</robot>
