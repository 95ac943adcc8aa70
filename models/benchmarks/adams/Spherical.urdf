<?xml version="1.0"?>
<!-- ADAMS test_Spherical_Case01.adm (Project Chrono data/testing/joints, BSD-3-Clause), translated:
     PART/02 (1 kg, IP 0.04 0.1 0.1 about its CM marker 0201 at QP 2 0 0, world axes) on JOINT/1
     SPHERICAL between the ground marker 0102 and the pendulum marker 0202, both at the origin.
     URDF has no spherical tree joint: the pendulum is a free body (floating joint; its link frame
     is the CM marker 0201) and the joint a spherical loop whose frames are the two markers. -->
<robot name="adams_spherical">
  <link name="ground">
    <visual><geometry><sphere radius="0.2"/></geometry></visual>
  </link>
  <link name="pendulum">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
    <!-- GRAPHICS/0201: box with its corner on marker 0203 (0, −0.1, −0.1), 4 × 0.2 × 0.2. -->
    <visual><geometry><box size="4 0.2 0.2"/></geometry></visual>
  </link>
  <joint name="pendulum_free" type="floating">
    <parent link="ground"/><child link="pendulum"/>
    <origin xyz="2 0 0"/>
  </joint>
  <loop name="spherical" type="spherical">
    <predecessor link="ground"><origin xyz="0 0 0"/></predecessor>   <!-- marker 0102 -->
    <successor link="pendulum"><origin xyz="-2 0 0"/></successor>    <!-- marker 0202 -->
  </loop>
</robot>
