<?xml version="1.0"?>
<!-- ADAMS RotSpring_Case01 (Project Chrono data/testing/joints, BSD-3-Clause): the revolute pendulum
     of test_Revolute_Case01 (ground marker 102, pendulum marker 202 at the origin, REULER
     180D,90D,180D = Rx(−90°): axis world +y; 1 kg, IP 0.04 0.1 0.1 about the CM marker 201 at
     QP 2 0 0) with a rotational spring-damper about the joint axis,
       torque on the pendulum  τ = −k θ − c θ̇,   k = 200 N·m/rad,  c = 10 N·m·s/rad,
     θ the joint angle (0 at the horizontal release). These are the values the ADAMS output files
     were computed with (Chrono's test_RotSpring, Case 1: ForceRz spring 200, damping 10), read
     back from the files themselves: at t = 5 s the pendulum is at rest at θ = 0.09782 rad with
     the spring torque 19.564 N·m, k = 200.0. The SFORCE/1 of test_RotSpring_Case01.adm
     (−1.0·RTOD·AZ − 0.05·RTOD·WZ, i.e. k = 57.30 N·m/rad, c = 2.865 N·m·s/rad) is not what
     produced them; README.md gives the evidence.

     loopsim has no torsional spring element (<spring_damper> acts along the line between two
     points; <dynamics damping> is a damper only; scene loads are functions of time only). The
     damping is the joint's own <dynamics damping="10"/> (joint_damping effect: τ = −c θ̇
     exactly). The stiffness is emulated exactly with existing elements:
       * a slider body on a prismatic joint along world x whose coordinate is tied to the
         joint angle by <mimic joint="revolute" multiplier="1"/>: s = R θ, R = 1 m/rad;
       * a <spring_damper> of stiffness k/R² = 200 N/m along the slider's line, from a ground
         point 1 m behind the slider to the slider, free length 1 m: its length is 1 + s, its
         potential ½ (k/R²) s² = ½ k θ², so its generalized force on θ is −k θ for every θ > −1 rad
         (the motion stays within 0 ≤ θ < 0.25 rad);
       * the slider's mass m_s = 0.01 kg adds the inertia m_s R² = 0.01 kg·m² about the joint
         axis, so the pendulum's izz (about that axis) is written as 0.1 − 0.01 = 0.09 kg·m²: the
         kinetic energy ½ (J_axis + m L²) θ̇² is the ADAMS one exactly. The slider moves
         horizontally, so gravity does no work on it; the revolute joint's reaction force and the
         moments it carries (about the axes normal to the joint axis) are those of the ADAMS
         joint, since the pendulum's motion is identical and the mimic row only acts about the
         axis. -->
<robot name="adams_rotspring">
  <link name="ground">
    <visual>
      <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.8"/></geometry>
    </visual>
  </link>
  <link name="pendulum">
    <inertial>
      <origin xyz="2 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <!-- izz = 0.1 (ADAMS IP, about the joint axis) − 0.01 (the slider's m_s R²). -->
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.09"/>
    </inertial>
    <visual>
      <origin xyz="2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.1" length="4"/></geometry>
    </visual>
    <visual>
      <geometry><cylinder radius="0.1" length="0.4"/></geometry>
    </visual>
  </link>
  <joint name="revolute" type="continuous">
    <parent link="ground"/><child link="pendulum"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="10"/>
  </joint>

  <!-- The torsional spring's stiffness, emulated (see above). -->
  <link name="spring_slider">
    <inertial>
      <mass value="0.01"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/>
    </inertial>
    <visual><geometry><box size="0.1 0.1 0.1"/></geometry></visual>
  </link>
  <joint name="spring_slide" type="prismatic">
    <parent link="ground"/><child link="spring_slider"/>
    <origin xyz="0 -1 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="0" velocity="0"/>
    <mimic joint="revolute" multiplier="1" offset="0"/>
  </joint>
  <spring_damper name="torsion_stiffness" stiffness="200" damping="0" free_length="1">
    <predecessor link="ground"><origin xyz="-1 -1 0"/></predecessor>
    <successor link="spring_slider"><origin xyz="0 0 0"/></successor>
  </spring_damper>
</robot>
