<?xml version="1.0"?>
<!-- A planar five-bar linkage in the xy plane in the "Extended URDF" layout (the convention of
     Gepetto's example-parallel-robots): robot.urdf is the open tree, and robot.yaml beside it
     names the frames the loop joins. Ground pivots at (0,0,0) (motor mot1) and (1,0,0) (mot2);
     proximal bars 1 m up the y axis, distal bars 0.7071 m at ±45° meeting at (0.5, 1.5, 0),
     where the frame links closedloop_A (on the left distal bar) and closedloop_B (on the right)
     coincide at the zero pose. Bars: 1 kg per metre, slender-rod inertias about their COM with a
     1e-3 kg·m² core. Two DOF (the motors); the loop's out-of-plane point row is redundant. -->
<robot name="five_bar">
  <material name="steel"><color rgba="0.62 0.64 0.68 1"/></material>
  <material name="orange"><color rgba="0.95 0.55 0.15 1"/></material>
  <material name="blue"><color rgba="0.2 0.45 0.85 1"/></material>

  <link name="base">
    <visual><origin xyz="0.5 -0.05 0"/><geometry><box size="1.3 0.1 0.1"/></geometry><material name="steel"/></visual>
  </link>

  <link name="left_proximal">
    <inertial><origin xyz="0 0.5 0"/><mass value="1"/>
      <inertia ixx="0.084333" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.084333"/></inertial>
    <visual><origin xyz="0 0.5 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.03" length="1"/></geometry><material name="orange"/></visual>
  </link>
  <link name="left_distal">
    <inertial><origin xyz="0.25 0.25 0" rpy="0 0 0.7853981633974483"/><mass value="0.7071"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.030463" iyz="0" izz="0.030463"/></inertial>
    <visual><origin xyz="0.25 0.25 0" rpy="0 1.5707963267948966 0.7853981633974483"/><geometry><cylinder radius="0.025" length="0.7071"/></geometry><material name="blue"/></visual>
  </link>
  <link name="right_proximal">
    <inertial><origin xyz="0 0.5 0"/><mass value="1"/>
      <inertia ixx="0.084333" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.084333"/></inertial>
    <visual><origin xyz="0 0.5 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.03" length="1"/></geometry><material name="orange"/></visual>
  </link>
  <link name="right_distal">
    <inertial><origin xyz="-0.25 0.25 0" rpy="0 0 -0.7853981633974483"/><mass value="0.7071"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.030463" iyz="0" izz="0.030463"/></inertial>
    <visual><origin xyz="-0.25 0.25 0" rpy="0 1.5707963267948966 2.356194490192345"/><geometry><cylinder radius="0.025" length="0.7071"/></geometry><material name="blue"/></visual>
  </link>
  <!-- The loop frames: massless links welded to the distal bars' tips. -->
  <link name="closedloop_A"/>
  <link name="closedloop_B"/>

  <joint name="mot1" type="continuous"><parent link="base"/><child link="left_proximal"/><axis xyz="0 0 1"/></joint>
  <joint name="left_elbow" type="continuous"><parent link="left_proximal"/><child link="left_distal"/><origin xyz="0 1 0"/><axis xyz="0 0 1"/></joint>
  <joint name="mot2" type="continuous"><parent link="base"/><child link="right_proximal"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="right_elbow" type="continuous"><parent link="right_proximal"/><child link="right_distal"/><origin xyz="0 1 0"/><axis xyz="0 0 1"/></joint>
  <joint name="left_tip" type="fixed"><parent link="left_distal"/><child link="closedloop_A"/><origin xyz="0.5 0.5 0"/></joint>
  <joint name="right_tip" type="fixed"><parent link="right_distal"/><child link="closedloop_B"/><origin xyz="-0.5 0.5 0"/></joint>
</robot>
