<?xml version="1.0"?>
<!-- ADAMS test_Universal_Case01.adm (Project Chrono data/testing/joints, BSD-3-Clause), translated:
     PART/02 (1 kg, IP 0.1 0.1 0.04 about its CM marker 0201 at QP 0 2 0 with REULER 0,90D,0 =
     Rx(90°), so the small 0.04 is about the pendulum's length, world y) on JOINT/1 HOOKE between
     the ground marker 0102 and the pendulum marker 0202, both at the origin with REULER 0,90D,0.
     An ADAMS Hooke joint keeps the x axis of I and the y axis of J perpendicular: the cross turns
     about x of I (fixed in the ground: world x) and y of J (fixed in the pendulum: world z at
     t = 0). The pendulum is a free body (floating joint; link frame = CM marker 0201) and the
     joint a universal loop: <axis> x of marker 0102, <axis2> y of marker 0202. -->
<robot name="adams_universal">
  <link name="ground">
    <!-- GRAPHICS/0101: cylinder on marker 0103 (−0.4, 0, 0), length 0.8 along world +x. -->
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.8"/></geometry>
    </visual>
  </link>
  <link name="pendulum">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.04"/>
    </inertial>
    <!-- GRAPHICS/0201: box 0.2 × 0.2 × 4 along the CM marker's z (world −y), centred on the CM. -->
    <visual><geometry><box size="0.2 0.2 4"/></geometry></visual>
  </link>
  <joint name="pendulum_free" type="floating">
    <parent link="ground"/><child link="pendulum"/>
    <origin xyz="0 2 0" rpy="1.5707963267948966 0 0"/>
  </joint>
  <loop name="hooke" type="universal">
    <predecessor link="ground"><origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/></predecessor>  <!-- marker 0102 -->
    <successor link="pendulum"><origin xyz="0 0 2" rpy="0 0 0"/></successor>                    <!-- marker 0202 -->
    <axis xyz="1 0 0"/>    <!-- x of marker 0102 -->
    <axis2 xyz="0 1 0"/>   <!-- y of marker 0202 -->
  </loop>
</robot>
