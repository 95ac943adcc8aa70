<?xml version="1.0"?>
<!-- IFToMM benchmark A05, the stiff flyball governor, with the data of MBS-BOS (A05 rst and
     createModel.cpp) and Exudyn's stiffFlyballGovernorKT.py (benchmark values): SI units, z up.
     - shaft: 1 x 0.01 x 0.01 m, 0.3 kg, revolute about z at its bottom (the origin), top at z = 1;
       free (no drive), started at 2 pi rad/s in the scene.
     - two rods 1 x 0.01 x 0.01 m, 0.3 kg, hinged to the shaft top at A, B = (+-0.05, 0, 1) about
       the tangential y axis, hanging outwards 30 deg below the horizontal at the zero pose; a 5 kg
       point mass at each free end (links mass_A, mass_B welded to the rods: one body each, the
       inertias combined exactly; a point mass is written as a 1 mm sphere, 2/5 m r^2 = 2e-6 kg m^2,
       negligible beside the 5 kg m^2 it has about the hinge, and it keeps check free of warnings).
     - slider 0.1 m cube, 3 kg, prismatic along the shaft axis (it turns with the shaft); its
       coordinate s is the height of its centre (0.5 m initially, set in the scene).
     - two spring-dampers K = 8e5 N/m, C = 4e4 N s/m, free length 0.5 m from the slider's side
       points E, F = centre +- (0.05, 0, 0) to the rod midpoints; at s = 0.5 and 30 deg their length
       is exactly 0.5 m. Rod inertias: solid bricks, m (L^2 + a^2)/12 across, m 2a^2/12 along. -->
<robot name="flyball">
  <material name="steel"><color rgba="0.62 0.64 0.68 1"/></material>
  <material name="orange"><color rgba="0.95 0.55 0.15 1"/></material>
  <material name="red"><color rgba="0.85 0.2 0.15 1"/></material>

  <link name="ground">
    <visual><origin xyz="0 0 -0.025"/><geometry><box size="0.3 0.3 0.05"/></geometry><material name="steel"/></visual>
  </link>
  <link name="shaft">
    <inertial>
      <origin xyz="0 0 0.5"/>
      <mass value="0.3"/>
      <inertia ixx="0.0250025" ixy="0" ixz="0" iyy="0.0250025" iyz="0" izz="5e-06"/>
    </inertial>
    <visual><origin xyz="0 0 0.5"/><geometry><box size="0.01 0.01 1"/></geometry><material name="steel"/></visual>
  </link>
  <!-- Rod frames at the hinges, the rod along +x (rod_A) or -x (rod_B) of its frame. -->
  <link name="rod_A">
    <inertial>
      <origin xyz="0.5 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="5e-06" ixy="0" ixz="0" iyy="0.0250025" iyz="0" izz="0.0250025"/>
    </inertial>
    <visual><origin xyz="0.5 0 0"/><geometry><box size="1 0.01 0.01"/></geometry><material name="orange"/></visual>
  </link>
  <link name="mass_A">
    <inertial>
      <mass value="5"/>
      <inertia ixx="2e-06" ixy="0" ixz="0" iyy="2e-06" iyz="0" izz="2e-06"/>
    </inertial>
    <visual><geometry><sphere radius="0.05"/></geometry><material name="red"/></visual>
  </link>
  <link name="rod_B">
    <inertial>
      <origin xyz="-0.5 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="5e-06" ixy="0" ixz="0" iyy="0.0250025" iyz="0" izz="0.0250025"/>
    </inertial>
    <visual><origin xyz="-0.5 0 0"/><geometry><box size="1 0.01 0.01"/></geometry><material name="orange"/></visual>
  </link>
  <link name="mass_B">
    <inertial>
      <mass value="5"/>
      <inertia ixx="2e-06" ixy="0" ixz="0" iyy="2e-06" iyz="0" izz="2e-06"/>
    </inertial>
    <visual><geometry><sphere radius="0.05"/></geometry><material name="red"/></visual>
  </link>
  <link name="slider">
    <inertial>
      <mass value="3"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.005"/>
    </inertial>
    <visual><geometry><box size="0.1 0.1 0.1"/></geometry><material name="steel"/></visual>
  </link>

  <joint name="shaft" type="continuous">
    <parent link="ground"/><child link="shaft"/>
    <axis xyz="0 0 1"/>
  </joint>
  <!-- rpy pitch 30 deg: the rod frames' x axes point along the rods, 30 deg below horizontal. -->
  <joint name="hinge_A" type="continuous">
    <parent link="shaft"/><child link="rod_A"/>
    <origin xyz="0.05 0 1" rpy="0 0.5235987755982988 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="hinge_B" type="continuous">
    <parent link="shaft"/><child link="rod_B"/>
    <origin xyz="-0.05 0 1" rpy="0 -0.5235987755982988 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="end_A" type="fixed">
    <parent link="rod_A"/><child link="mass_A"/>
    <origin xyz="1 0 0"/>
  </joint>
  <joint name="end_B" type="fixed">
    <parent link="rod_B"/><child link="mass_B"/>
    <origin xyz="-1 0 0"/>
  </joint>
  <!-- s: the height of the slider centre above the shaft bottom. -->
  <joint name="s" type="prismatic">
    <parent link="shaft"/><child link="slider"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="1" effort="1e6" velocity="100"/>
  </joint>

  <spring_damper name="spring_E" stiffness="8e5" damping="4e4" free_length="0.5">
    <predecessor link="slider"><origin xyz="0.05 0 0"/></predecessor>
    <successor link="rod_A"><origin xyz="0.5 0 0"/></successor>
  </spring_damper>
  <spring_damper name="spring_F" stiffness="8e5" damping="4e4" free_length="0.5">
    <predecessor link="slider"><origin xyz="-0.05 0 0"/></predecessor>
    <successor link="rod_B"><origin xyz="-0.5 0 0"/></successor>
  </spring_damper>
</robot>
