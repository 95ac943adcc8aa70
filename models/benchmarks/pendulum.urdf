<?xml version="1.0"?>
<!-- IFToMM / UDC benchmark A01, the planar simple pendulum: a 1 kg lumped mass P1 on a massless
     link of 1 m, revolute to ground at the origin about z (motion in the xy plane, gravity -y in
     the scene), released at rest horizontal with P1 = (1, 0) (the zero pose).
     loopsim needs a rigid body, so the point mass is a body whose centre of mass is P1 with an
     isotropic inertia J = 1e-9 kg m^2 about it (a "tiny-inertia body"). J lengthens the period by
     the factor sqrt(1 + J / (m l^2)) = 1 + 5e-10; the resulting drift of P1 from the point-mass
     solution is at most |v|max * 5e-10 * t = 2.2e-9 m/s * t (2.2e-8 m at 10 s, 4.4e-6 m at
     2000 s), below every tolerance of the benchmark (README.md in this folder). -->
<robot name="pendulum">
  <link name="ground">
    <visual>
      <geometry><sphere radius="0.03"/></geometry>
    </visual>
  </link>
  <link name="rod">
    <inertial>
      <origin xyz="1 0 0"/>
      <mass value="1"/>
      <inertia ixx="1e-9" ixy="0" ixz="0" iyy="1e-9" iyz="0" izz="1e-9"/>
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
  <joint name="O" type="continuous">
    <parent link="ground"/><child link="rod"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
</robot>
