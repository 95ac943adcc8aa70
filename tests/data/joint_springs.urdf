<?xml version="1.0"?>
<!-- A lid on a hinge with a return spring, and a block on a sprung rail: the <joint_spring>
     element on a revolute and on a prismatic joint (a seed of the URDF fuzz target too). -->
<robot name="joint_springs">
  <link name="world"/>
  <link name="lid">
    <inertial><origin xyz="0.2 0 0"/><mass value="1.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
  </link>
  <joint name="hinge" type="revolute">
    <parent link="world"/><child link="lid"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="0" velocity="0"/>
  </joint>
  <link name="block">
    <inertial><mass value="2"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
  </link>
  <joint name="rail" type="prismatic">
    <parent link="world"/><child link="block"/><origin xyz="0 1 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="0" velocity="0"/>
  </joint>
  <joint_spring name="lid_return" joint="hinge" stiffness="20" damping="0.2" reference="-0.3"/>
  <joint_spring name="rail_spring" joint="rail" stiffness="50" reference="0.1"/>
</robot>
