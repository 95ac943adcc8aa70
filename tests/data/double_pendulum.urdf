<?xml version="1.0"?>
<!-- Double pendulum in the xz plane (axes along y), for comparison with a joint-coordinate
     integration: link 1 (2 kg, COM 0.6 m from the pivot, Iyy 0.05), link 2 (1 kg, COM 0.4 m from
     its pivot at 1 m on link 1, Iyy 0.02). Off-axis inertias differ so the gyroscopic terms are
     exercised if the motion left the plane (it must not). -->
<robot name="double_pendulum">
  <link name="ground"/>
  <link name="link1">
    <inertial><origin xyz="0.6 0 0"/><mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.045"/></inertial>
  </link>
  <link name="link2">
    <inertial><origin xyz="0.4 0 0"/><mass value="1"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.018"/></inertial>
  </link>
  <joint name="j1" type="continuous"><parent link="ground"/><child link="link1"/><axis xyz="0 1 0"/></joint>
  <joint name="j2" type="continuous"><parent link="link1"/><child link="link2"/><origin xyz="1 0 0"/><axis xyz="0 1 0"/></joint>
</robot>
