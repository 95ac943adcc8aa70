<?xml version="1.0"?>
<!-- Andrews' squeezing mechanism (IFToMM benchmark A03; Hairer & Wanner, Solving ODEs II, VII.7;
     the Test Set for IVP Solvers, problem "andrews"): 7 rigid bodies in the xy plane, O at the
     origin, no gravity; data in SI units exactly as the test set's andpar/andfunc (README.md).

     The test set's 7 angle coordinates are loopsim's 7 tree-joint coordinates (revolute about +z,
     zero where the angle is zero, every link frame parallel to its parent's at zero):
       beta    ground -> body1 at O            absolute angle of body 1 (F = rr (cos b, sin b))
       Theta   body1  -> body2 at F            body 2 relative to body 1 (E = F - d e(beta+Theta))
       gamma   ground -> body3 at B            absolute angle of body 3 (E = B + ss (sin g, -cos g))
       delta   ground -> body5 at A            absolute angle of body 5 (G = A + zt e(delta))
       Phi     body5  -> body4 at G            body 4 relative to body 5 (E = G + e (sin, -cos)(Phi+delta))
       epsilon ground -> body7 at A            absolute angle of body 7 (H = A + u (sin e, -cos e))
       Omega   body7  -> body6 at H            body 6 relative to body 7 (E = H + zf e(Omega+epsilon))
     with e(a) = (cos a, sin a). The test set's 6 constraints g1..g6 (the point E reached through
     bodies 3, 4 and 6 equals E on body 2) are the three revolute <loop>s E_3, E_4, E_6 at E.
     As planar loops written in 3D each has 3 redundant rows; DOF 1.

     Centres of mass (from the test set's mass matrix and velocity terms): body 1 at ra from O,
     body 2 at da from F towards E, body 4 at e - ea from G towards E, body 6 at zf - fa from H
     towards E. Bodies 3, 5, 7 turn about fixed pivots, where only the inertia about the pivot
     enters (m3 (sa^2 + sb^2) + I3, m5 (ta^2 + tb^2) + I5, m7 (ua^2 + ub^2) + I7), so the direction
     of their COM offsets is immaterial; they are placed at (sb, -sa), (ta, tb), (ub, -ua).
     Inertias: izz = I_k as given; the out-of-plane ixx = iyy = I_k / 2 (a thin lamina) are held by
     the joints and do not enter the planar motion. -->
<robot name="andrews">
  <material name="steel"><color rgba="0.62 0.64 0.68 1"/></material>
  <material name="orange"><color rgba="0.95 0.55 0.15 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.85 1"/></material>

  <link name="ground">
    <visual><origin xyz="0 0 -0.002"/><geometry><cylinder radius="0.002" length="0.002"/></geometry><material name="steel"/></visual>
    <visual><origin xyz="-0.06934 -0.00227 -0.002"/><geometry><cylinder radius="0.002" length="0.002"/></geometry><material name="steel"/></visual>
    <visual><origin xyz="-0.03635 0.03273 -0.002"/><geometry><cylinder radius="0.002" length="0.002"/></geometry><material name="steel"/></visual>
    <visual><origin xyz="0.014 0.072 -0.002"/><geometry><cylinder radius="0.002" length="0.002"/></geometry><material name="steel"/></visual>
  </link>

  <!-- body 1: crank O-F, rr = 0.007 -->
  <link name="body1">
    <inertial>
      <origin xyz="0.00092 0 0"/>
      <mass value="0.04325"/>
      <inertia ixx="1.097e-06" ixy="0" ixz="0" iyy="1.097e-06" iyz="0" izz="2.194e-06"/>
    </inertial>
    <visual><origin xyz="0.0035 0 0"/><geometry><box size="0.007 0.002 0.001"/></geometry><material name="orange"/></visual>
  </link>
  <!-- body 2: F-E, d = 0.028, COM da = 0.0115 from F -->
  <link name="body2">
    <inertial>
      <origin xyz="-0.0115 0 0"/>
      <mass value="0.00365"/>
      <inertia ixx="2.205e-07" ixy="0" ixz="0" iyy="2.205e-07" iyz="0" izz="4.41e-07"/>
    </inertial>
    <visual><origin xyz="-0.014 0 0"/><geometry><box size="0.028 0.002 0.001"/></geometry><material name="steel"/></visual>
  </link>
  <!-- body 3: triangle B-E-D, E = (0, -ss), D = (sd, -sc) -->
  <link name="body3">
    <inertial>
      <origin xyz="0.01043 -0.01874 0"/>
      <mass value="0.02373"/>
      <inertia ixx="2.6275e-06" ixy="0" ixz="0" iyy="2.6275e-06" iyz="0" izz="5.255e-06"/>
    </inertial>
    <visual><origin xyz="0 -0.0175 0"/><geometry><box size="0.002 0.035 0.001"/></geometry><material name="blue"/></visual>
    <visual><origin xyz="0.01 -0.009 0" rpy="0 0 -0.7328151017865066"/><geometry><box size="0.0269 0.002 0.001"/></geometry><material name="blue"/></visual>
  </link>
  <!-- body 5: A-G, zt = 0.04 -->
  <link name="body5">
    <inertial>
      <origin xyz="0.02308 0.00916 0"/>
      <mass value="0.0705"/>
      <inertia ixx="5.845e-06" ixy="0" ixz="0" iyy="5.845e-06" iyz="0" izz="1.169e-05"/>
    </inertial>
    <visual><origin xyz="0.02 0 0"/><geometry><box size="0.04 0.002 0.001"/></geometry><material name="orange"/></visual>
  </link>
  <!-- body 4: G-E, e = 0.02, COM e - ea from G -->
  <link name="body4">
    <inertial>
      <origin xyz="0 -0.00579 0"/>
      <mass value="0.00706"/>
      <inertia ixx="2.8335e-07" ixy="0" ixz="0" iyy="2.8335e-07" iyz="0" izz="5.667e-07"/>
    </inertial>
    <visual><origin xyz="0 -0.01 0"/><geometry><box size="0.002 0.02 0.001"/></geometry><material name="steel"/></visual>
  </link>
  <!-- body 7: A-H, u = 0.04 -->
  <link name="body7">
    <inertial>
      <origin xyz="0.00449 -0.01228 0"/>
      <mass value="0.05498"/>
      <inertia ixx="9.56e-06" ixy="0" ixz="0" iyy="9.56e-06" iyz="0" izz="1.912e-05"/>
    </inertial>
    <visual><origin xyz="0 -0.02 0"/><geometry><box size="0.002 0.04 0.001"/></geometry><material name="orange"/></visual>
  </link>
  <!-- body 6: H-E, zf = 0.02, COM zf - fa from H -->
  <link name="body6">
    <inertial>
      <origin xyz="0.00579 0 0"/>
      <mass value="0.00706"/>
      <inertia ixx="2.8335e-07" ixy="0" ixz="0" iyy="2.8335e-07" iyz="0" izz="5.667e-07"/>
    </inertial>
    <visual><origin xyz="0.01 0 0"/><geometry><box size="0.02 0.002 0.001"/></geometry><material name="steel"/></visual>
  </link>

  <joint name="beta" type="continuous">
    <parent link="ground"/><child link="body1"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="Theta" type="continuous">
    <parent link="body1"/><child link="body2"/>
    <origin xyz="0.007 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="gamma" type="continuous">
    <parent link="ground"/><child link="body3"/>
    <origin xyz="-0.03635 0.03273 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="delta" type="continuous">
    <parent link="ground"/><child link="body5"/>
    <origin xyz="-0.06934 -0.00227 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="Phi" type="continuous">
    <parent link="body5"/><child link="body4"/>
    <origin xyz="0.04 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="epsilon" type="continuous">
    <parent link="ground"/><child link="body7"/>
    <origin xyz="-0.06934 -0.00227 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="Omega" type="continuous">
    <parent link="body7"/><child link="body6"/>
    <origin xyz="0 -0.04 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <!-- The point E, shared by bodies 2, 3, 4 and 6 (test-set constraints g1-g2, g3-g4, g5-g6). -->
  <loop name="E_3" type="revolute">
    <predecessor link="body2"><origin xyz="-0.028 0 0"/></predecessor>
    <successor link="body3"><origin xyz="0 -0.035 0"/></successor>
    <axis xyz="0 0 1"/>
  </loop>
  <loop name="E_4" type="revolute">
    <predecessor link="body2"><origin xyz="-0.028 0 0"/></predecessor>
    <successor link="body4"><origin xyz="0 -0.02 0"/></successor>
    <axis xyz="0 0 1"/>
  </loop>
  <loop name="E_6" type="revolute">
    <predecessor link="body2"><origin xyz="-0.028 0 0"/></predecessor>
    <successor link="body6"><origin xyz="0.02 0 0"/></successor>
    <axis xyz="0 0 1"/>
  </loop>

  <!-- The spring c0 = 4530 N/m, l0 = 0.07785 m between the fixed point C and D on body 3. -->
  <spring_damper name="spring" stiffness="4530" damping="0" free_length="0.07785">
    <predecessor link="ground"><origin xyz="0.014 0.072 0"/></predecessor>
    <successor link="body3"><origin xyz="0.02 -0.018 0"/></successor>
  </spring_damper>
</robot>
