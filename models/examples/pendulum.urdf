<?xml version="1.0"?>
<!-- A pendulum: a 1 kg bob (a 0.05 m radius sphere, J = 2/5 m r² = 1e-3 kg·m²) 1 m from a pivot on
     the world y axis, released horizontal (the bob on +x at the zero pose). -->
<robot name="pendulum">
  <link name="ground"/>
  <link name="arm">
    <inertial>
      <origin xyz="1 0 0"/>
      <mass value="1"/>
      <inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="1"/></geometry>
    </visual>
    <visual>
      <origin xyz="1 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="red"><color rgba="0.85 0.2 0.15 1"/></material>
    </visual>
  </link>
  <joint name="pivot" type="continuous">
    <parent link="ground"/><child link="arm"/>
    <axis xyz="0 1 0"/>
  </joint>
</robot>
