<?xml version="1.0"?>
<!-- IFToMM benchmark A04, the Bricard mechanism: five rods of 1 m and 1 kg with a 0.1 m square
     section (solid-brick inertias about the COM: m (L^2 + a^2)/12 = 0.0841667 kg m^2 across,
     m 2a^2/12 = 0.0016667 kg m^2 along the rod) and six revolute joints at corners of the unit cube,
     in the layout of Exudyn's bricardMechanism.py: P0 = (0,0,0), P1 = (1,0,0), P2 = (1,-1,0),
     P3 = (1,-1,1), P4 = (0,-1,1), P5 = (0,0,1); rod i spans P_i -> P_i+1, the ground closes
     P5 -> P0; joint axes at P0..P5 = y, z, x, y, z, x. As a tree: ground -> rod0 -> ... -> rod4
     (joints P0..P4), closed by the revolute <loop> P5 between rod4 and the ground. The zero pose
     is the cube configuration (every link frame world-aligned at its joint P_i).
     30 coordinates, 30 rows: Gruebler gives 0 DOF, but the rank of Phi_q is 29 — one row is
     permanently redundant (loopsim check names it) and the linkage has 1 DOF. -->
<robot name="bricard">
  <material name="steel"><color rgba="0.62 0.64 0.68 1"/></material>
  <material name="orange"><color rgba="0.95 0.55 0.15 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.85 1"/></material>

  <link name="ground">
    <visual>
      <origin xyz="0 0 0.5"/>
      <geometry><box size="0.1 0.1 1"/></geometry>
      <material name="steel"/>
    </visual>
  </link>
  <link name="rod0">
    <inertial>
      <origin xyz="0.5 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.001666666666666667" ixy="0" ixz="0" iyy="0.08416666666666667" iyz="0" izz="0.08416666666666667"/>
    </inertial>
    <visual><origin xyz="0.5 0 0"/><geometry><box size="1 0.1 0.1"/></geometry><material name="orange"/></visual>
  </link>
  <link name="rod1">
    <inertial>
      <origin xyz="0 -0.5 0"/>
      <mass value="1"/>
      <inertia ixx="0.08416666666666667" ixy="0" ixz="0" iyy="0.001666666666666667" iyz="0" izz="0.08416666666666667"/>
    </inertial>
    <visual><origin xyz="0 -0.5 0"/><geometry><box size="0.1 1 0.1"/></geometry><material name="blue"/></visual>
  </link>
  <link name="rod2">
    <inertial>
      <origin xyz="0 0 0.5"/>
      <mass value="1"/>
      <inertia ixx="0.08416666666666667" ixy="0" ixz="0" iyy="0.08416666666666667" iyz="0" izz="0.001666666666666667"/>
    </inertial>
    <visual><origin xyz="0 0 0.5"/><geometry><box size="0.1 0.1 1"/></geometry><material name="orange"/></visual>
  </link>
  <link name="rod3">
    <inertial>
      <origin xyz="-0.5 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.001666666666666667" ixy="0" ixz="0" iyy="0.08416666666666667" iyz="0" izz="0.08416666666666667"/>
    </inertial>
    <visual><origin xyz="-0.5 0 0"/><geometry><box size="1 0.1 0.1"/></geometry><material name="blue"/></visual>
  </link>
  <link name="rod4">
    <inertial>
      <origin xyz="0 0.5 0"/>
      <mass value="1"/>
      <inertia ixx="0.08416666666666667" ixy="0" ixz="0" iyy="0.001666666666666667" iyz="0" izz="0.08416666666666667"/>
    </inertial>
    <visual><origin xyz="0 0.5 0"/><geometry><box size="0.1 1 0.1"/></geometry><material name="orange"/></visual>
  </link>

  <joint name="P0" type="continuous">
    <parent link="ground"/><child link="rod0"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="P1" type="continuous">
    <parent link="rod0"/><child link="rod1"/>
    <origin xyz="1 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="P2" type="continuous">
    <parent link="rod1"/><child link="rod2"/>
    <origin xyz="0 -1 0"/>
    <axis xyz="1 0 0"/>
  </joint>
  <joint name="P3" type="continuous">
    <parent link="rod2"/><child link="rod3"/>
    <origin xyz="0 0 1"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="P4" type="continuous">
    <parent link="rod3"/><child link="rod4"/>
    <origin xyz="-1 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <loop name="P5" type="revolute">
    <predecessor link="rod4"><origin xyz="0 1 0"/></predecessor>
    <successor link="ground"><origin xyz="0 0 1"/></successor>
    <axis xyz="1 0 0"/>
  </loop>
</robot>
