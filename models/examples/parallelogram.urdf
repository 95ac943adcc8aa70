<?xml version="1.0"?>
<!-- A parallelogram four-bar in the xy plane: cranks AB and DC of 1 m on ground pivots
     A = (0,0,0) and D = (2,0,0), coupler BC of 2 m; 1 kg per metre, slender-bar inertias with a
     1e-3 kg·m² core. Every full turn passes twice through the singular collinear position
     (cranks along x), where the mechanism can switch to the anti-parallelogram branch and the
     rank of Φ_q drops (DOF 1 → 2). On the parallelogram branch the coupler never turns. -->
<robot name="parallelogram">
  <link name="ground">
    <visual>
      <origin xyz="1 -0.05 0"/>
      <geometry><box size="2.4 0.1 0.1"/></geometry>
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
      <geometry><cylinder radius="0.03" length="1"/></geometry>
      <material name="orange"><color rgba="0.95 0.55 0.15 1"/></material>
    </visual>
  </link>
  <link name="coupler">
    <inertial>
      <origin xyz="1 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.667667" iyz="0" izz="0.667667"/>
    </inertial>
    <visual>
      <origin xyz="1 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="2"/></geometry>
      <material name="steel"><color rgba="0.62 0.64 0.68 1"/></material>
    </visual>
  </link>
  <link name="rocker">
    <inertial>
      <origin xyz="0 0.5 0"/>
      <mass value="1"/>
      <inertia ixx="0.084333" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.084333"/>
    </inertial>
    <visual>
      <origin xyz="0 0.5 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.03" length="1"/></geometry>
      <material name="orange"><color rgba="0.95 0.55 0.15 1"/></material>
    </visual>
  </link>
  <joint name="crank_pivot" type="continuous">
    <parent link="ground"/><child link="crank"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="crank_coupler" type="continuous">
    <parent link="crank"/><child link="coupler"/>
    <origin xyz="0 1 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="rocker_pivot" type="continuous">
    <parent link="ground"/><child link="rocker"/>
    <origin xyz="2 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <loop name="coupler_rocker" type="revolute">
    <predecessor link="coupler"><origin xyz="2 0 0"/></predecessor>
    <successor link="rocker"><origin xyz="0 1 0"/></successor>
    <axis xyz="0 0 1"/>
  </loop>
</robot>
