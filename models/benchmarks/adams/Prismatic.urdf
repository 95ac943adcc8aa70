<?xml version="1.0"?>
<!-- ADAMS test_Prismatic_Case01.adm (Project Chrono data/testing/joints, BSD-3-Clause), translated:
     PART/02 (1 kg, IP 0.04 0.1 0.1 about its CM marker 0201 at QP 2 0 0, axes of the world) on
     JOINT/1 TRANSLATIONAL between the ground marker 0102 and the pendulum marker 0202, both at the
     origin with the world's axes: the translation is along their common z axis, world +z. Under
     gravity along −z the joint carries no load and the body falls freely (122.6 m in 5 s). The
     URDF joint frame is marker 0102, the child link frame marker 0202. -->
<robot name="adams_prismatic">
  <link name="ground">
    <visual><geometry><cylinder radius="0.05" length="0.4"/></geometry></visual>
  </link>
  <link name="pendulum">
    <inertial>
      <origin xyz="2 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
    <visual>
      <origin xyz="2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.1" length="4"/></geometry>
    </visual>
  </link>
  <!-- No travel limit in ADAMS; URDF requires <limit> on a prismatic joint, and loopsim does not
       enforce it: ±1000 m. -->
  <joint name="translational" type="prismatic">
    <parent link="ground"/><child link="pendulum"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1000" upper="1000" effort="0" velocity="0"/>
  </joint>
</robot>
