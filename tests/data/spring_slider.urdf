<?xml version="1.0"?>
<!-- A 2 kg slider on a prismatic joint along x, tied to the ground by a spring-damper
     (k = 200 N/m, c = 4 N·s/m, free length 1 m) between the ground point (-1, 0, 0) and the
     slider's origin: at x = 0 the spring is at its free length. -->
<robot name="spring_slider">
  <link name="ground"/>
  <link name="slider">
    <inertial><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="ground"/><child link="slider"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="100" velocity="10"/>
  </joint>
  <spring_damper name="spring" stiffness="200" damping="4" free_length="1">
    <predecessor link="ground"><origin xyz="-1 0 0"/></predecessor>
    <successor link="slider"/>
  </spring_damper>
</robot>
