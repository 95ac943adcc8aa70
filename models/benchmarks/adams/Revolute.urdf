<?xml version="1.0"?>
<!-- ADAMS test_Revolute_Case01.adm (Project Chrono data/testing/joints, BSD-3-Clause), translated:
     PART/02 (1 kg, IP 0.04 0.1 0.1 about its CM marker 0201 at QP 2 0 0) hangs from the ground by
     JOINT/1 REVOLUTE between the ground marker 0102 and the pendulum marker 0202, both at the
     origin with REULER 180D,90D,180D (body 3-1-3: Rz(180°)·Rx(90°)·Rz(180°) = Rx(−90°)), so the
     joint's z axis (ADAMS's revolute axis) is the world +y axis. The URDF joint frame is marker
     0102 and the child link frame is marker 0202; the CM marker 0201 has the same axes, at (2, 0, 0)
     in them. Released at rest, horizontal, under ACCGRAV KGRAV = −9.80665. -->
<robot name="adams_revolute">
  <link name="ground">
    <!-- GRAPHICS/0101: cylinder on marker 0103 (0, −0.4, 0), length 0.8 along world +y. -->
    <visual>
      <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.8"/></geometry>
    </visual>
  </link>
  <link name="pendulum">
    <inertial>
      <origin xyz="2 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
    <!-- GRAPHICS/0201: cylinder on marker 0203 (REULER 90D,90D,0: z along world +x), length 4. -->
    <visual>
      <origin xyz="2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.1" length="4"/></geometry>
    </visual>
    <!-- GRAPHICS/0202: cylinder on marker 0204 (0, −0.2, 0), length 0.4 along world +y (link z). -->
    <visual>
      <geometry><cylinder radius="0.1" length="0.4"/></geometry>
    </visual>
  </link>
  <joint name="revolute" type="continuous">
    <parent link="ground"/><child link="pendulum"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
</robot>
