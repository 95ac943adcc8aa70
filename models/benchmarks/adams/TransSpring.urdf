<?xml version="1.0"?>
<!-- ADAMS TranSpring_Case01 (Project Chrono data/testing/joints, BSD-3-Clause): a free 1 kg body
     (IP 0.04 0.1 0.1 about its CM) released at rest at the origin, held only by a translational
     spring-damper between the ground point at the origin and its CM,
       force on the body  F = −(k (ℓ − ℓ0) + c ℓ̇) u,  k = 10 N/m, c = 0.5 N·s/m, ℓ0 = 0,
     u the unit vector from the ground point to the CM: a zero-length spring, so under gravity the
     body moves along world z only (it settles at z = −m g / k = −0.98 m). These are the values the
     ADAMS output files were computed with (Chrono's test_TransSpring, Case 1: the pendulum at the
     origin, spring 10, damping 0.5, free length = initial distance = 0), read back from the files:
     the CM stays at x = y = 0 for all t and the first rows give F_z(t) = k z + c ż with k = 10,
     c = 0.5. The test_TransSpring_Case01.adm in the shared folder (CM at (0, 2, 0), SFORCE
     −100·(DM − 2) − 1.0·VR) is not what produced them; README.md gives the evidence.
     The body is a free body (floating joint); its link frame is the CM marker. The spring
     direction is undefined at ℓ = 0 (t = 0 only, where the force is zero anyway). -->
<robot name="adams_transpring">
  <link name="ground">
    <visual><geometry><sphere radius="0.05"/></geometry></visual>
  </link>
  <link name="pendulum">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
    <visual><geometry><box size="4 0.2 0.2"/></geometry></visual>
  </link>
  <joint name="pendulum_free" type="floating">
    <parent link="ground"/><child link="pendulum"/>
    <origin xyz="0 0 0"/>
  </joint>
  <spring_damper name="spring" stiffness="10" damping="0.5" free_length="0">
    <predecessor link="ground"><origin xyz="0 0 0"/></predecessor>   <!-- marker 204 -->
    <successor link="pendulum"><origin xyz="0 0 0"/></successor>     <!-- marker 205, the CM -->
  </spring_damper>
</robot>
