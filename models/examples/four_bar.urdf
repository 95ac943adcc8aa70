<?xml version="1.0"?>
<!-- A planar crank-rocker four-bar in the xy plane, closed with a canonical <loop>.
     Ground pivots A = (0,0,0) and D = (3,0,0); crank AB = 1 m (B = (0,1,0) at the zero pose),
     coupler BC with C = (3,4,0), rocker DC = 4 m. Link frames stay parallel to the world frame at
     the zero pose, so every loop offset is exact and the zero pose is closed. Bars: 1 kg per metre,
     slender-rod inertias about their COM with a 1e-3 kg·m² core so the tensors are positive
     definite. The axes are all parallel (z): three of the loop's five rows are redundant. -->
<robot name="four_bar">
  <material name="steel"><color rgba="0.62 0.64 0.68 1"/></material>
  <material name="orange"><color rgba="0.95 0.55 0.15 1"/></material>

  <link name="ground">
    <visual>
      <origin xyz="1.5 -0.05 0"/>
      <geometry><box size="3.4 0.1 0.1"/></geometry>
      <material name="steel"/>
    </visual>
  </link>

  <link name="crank">
    <inertial>
      <origin xyz="0 0.5 0"/>
      <mass value="1"/>
      <inertia ixx="0.084333" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.084333"/>
    </inertial>
    <visual>
      <origin xyz="0 0.5 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04" length="1"/></geometry>
      <material name="orange"/>
    </visual>
  </link>

  <!-- Coupler B→C: 3√2 m along (1,1,0)/√2, mass 4.2426 kg; I = m L²/12 (I₃ − u uᵀ) + 1e-3 I₃. -->
  <link name="coupler">
    <inertial>
      <origin xyz="1.5 1.5 0"/>
      <mass value="4.2426"/>
      <inertia ixx="3.18295" ixy="-3.18195" ixz="0" iyy="3.18295" iyz="0" izz="6.3649"/>
    </inertial>
    <visual>
      <origin xyz="1.5 1.5 0" rpy="0 1.5707963267948966 0.7853981633974483"/>
      <geometry><cylinder radius="0.04" length="4.2426"/></geometry>
      <material name="steel"/>
    </visual>
  </link>

  <link name="rocker">
    <inertial>
      <origin xyz="0 2 0"/>
      <mass value="4"/>
      <inertia ixx="5.334333" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="5.334333"/>
    </inertial>
    <visual>
      <origin xyz="0 2 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04" length="4"/></geometry>
      <material name="orange"/>
    </visual>
  </link>

  <joint name="crank_pivot" type="continuous">
    <parent link="ground"/><child link="crank"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="crank_coupler" type="continuous">
    <parent link="crank"/><child link="coupler"/>
    <origin xyz="0 1 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="rocker_pivot" type="continuous">
    <parent link="ground"/><child link="rocker"/>
    <origin xyz="3 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <loop name="coupler_rocker" type="revolute">
    <predecessor link="coupler"><origin xyz="3 3 0"/></predecessor>
    <successor link="rocker"><origin xyz="0 4 0"/></successor>
    <axis xyz="0 0 1"/>
  </loop>
</robot>
