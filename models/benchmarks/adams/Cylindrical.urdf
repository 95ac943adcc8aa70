<?xml version="1.0"?>
<!-- ADAMS test_Cylindrical_Case01.adm (Project Chrono data/testing/joints, BSD-3-Clause), translated:
     PART/02 (1 kg, IP 0.04 0.1 0.1 about its CM marker 0201 at QP 2 0 0, world axes) on JOINT/1
     CYLINDRICAL between the ground marker 0102 and the pendulum marker 0202, both at the origin
     with world axes: rotation about and translation along their z axis, world +z. Under gravity
     along −z the joint carries no load: free fall, no rotation. The pendulum is a free body
     (floating joint; link frame = CM marker 0201) and the joint a cylindrical loop. -->
<robot name="adams_cylindrical">
  <link name="ground">
    <!-- GRAPHICS/0101: cylinder on marker 0103 (0, 0, −2), length 4 along world z. -->
    <visual><geometry><cylinder radius="0.05" length="4"/></geometry></visual>
  </link>
  <link name="pendulum">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.1" length="4"/></geometry>
    </visual>
  </link>
  <joint name="pendulum_free" type="floating">
    <parent link="ground"/><child link="pendulum"/>
    <origin xyz="2 0 0"/>
  </joint>
  <loop name="cylindrical" type="cylindrical">
    <predecessor link="ground"><origin xyz="0 0 0"/></predecessor>   <!-- marker 0102 -->
    <successor link="pendulum"><origin xyz="-2 0 0"/></successor>    <!-- marker 0202 -->
    <axis xyz="0 0 1"/>
  </loop>
</robot>
