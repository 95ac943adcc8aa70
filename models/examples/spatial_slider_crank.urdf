<?xml version="1.0"?>
<!-- A spatial slider-crank: the crank turns about the world x axis at the origin (radius 0.1 m,
     tip P = (0, 0.1, 0) at the zero pose); the slider runs along the line y = z = 0.3 m, parallel
     to x, and sits at x = 0.6 m at the zero pose; the 0.7 m connecting rod joins them with a
     spherical joint at the crank and a universal joint at the slider ((0.6, 0.2, 0.3) has length
     0.7 exactly, so the zero pose is closed). The rod is a free body in the tree (floating joint)
     held only by the two loops. Grübler: 18 − (5 + 5 + 3 + 4) = 1 DOF, no redundant rows. -->
<robot name="spatial_slider_crank">
  <material name="steel"><color rgba="0.62 0.64 0.68 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.85 1"/></material>

  <link name="ground">
    <visual>
      <origin xyz="0.6 0.3 0.3" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="1.2"/></geometry>
      <material name="steel"/>
    </visual>
  </link>

  <link name="crank">
    <inertial>
      <origin xyz="0 0.05 0"/>
      <mass value="0.12"/>
      <inertia ixx="1.2e-4" ixy="0" ixz="0" iyy="1.0e-5" iyz="0" izz="1.2e-4"/>
    </inertial>
    <visual>
      <origin xyz="0 0.05 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.01" length="0.1"/></geometry>
      <material name="blue"/>
    </visual>
  </link>

  <link name="slider">
    <inertial>
      <mass value="2"/>
      <inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/>
    </inertial>
    <visual>
      <geometry><box size="0.08 0.05 0.05"/></geometry>
      <material name="blue"/>
    </visual>
  </link>

  <!-- Rod frame at P; its tip is at (0.6, 0.2, 0.3) in the rod frame. -->
  <link name="rod">
    <inertial>
      <origin xyz="0.3 0.1 0.15"/>
      <mass value="0.5"/>
      <inertia ixx="0.0125" ixy="-0.0015" ixz="-0.00225" iyy="0.0195" iyz="-0.00075" izz="0.01775"/>
    </inertial>
    <visual>
      <origin xyz="0.3 0.1 0.15" rpy="0 -0.4429110441 0.3217505544"/>
      <geometry><box size="0.7 0.015 0.015"/></geometry>
      <material name="steel"/>
    </visual>
  </link>

  <joint name="crank_pivot" type="continuous">
    <parent link="ground"/><child link="crank"/>
    <axis xyz="1 0 0"/>
    <dynamics damping="0.002"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="ground"/><child link="slider"/>
    <origin xyz="0.6 0.3 0.3"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="100" velocity="10"/>
  </joint>
  <joint name="rod_free" type="floating">
    <parent link="ground"/><child link="rod"/>
    <origin xyz="0 0.1 0"/>
  </joint>

  <loop name="crank_rod" type="spherical">
    <predecessor link="crank"><origin xyz="0 0.1 0"/></predecessor>
    <successor link="rod"><origin xyz="0 0 0"/></successor>
  </loop>
  <!-- Universal: <axis> fixed in the slider (z), <axis2> fixed in the rod, perpendicular to the
       rod and to <axis> at the zero pose. -->
  <loop name="rod_slider" type="universal">
    <predecessor link="slider"><origin xyz="0 0 0"/></predecessor>
    <successor link="rod"><origin xyz="0.6 0.2 0.3"/></successor>
    <axis xyz="0 0 1"/>
    <axis2 xyz="1 -3 0"/>
  </loop>
</robot>
