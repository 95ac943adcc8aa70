# The spatial slider-crank (spherical and universal joints) started from rest by a constant crank
# torque of 0.02 N·m against viscous damping at the crank bearing (0.002 N·m·s: a 10 rad/s
# terminal speed without the linkage), under gravity.
model: spatial_slider_crank.urdf
duration: 5.0
gravity: [0, 0, -9.81]
effects: [gravity, joint_damping]
loads:
  - {joint: crank_pivot, effort: 0.02}
solver: {method: mlp, integrator: dopri5, tolerance: 1.0e-8, step: 1.0e-3, projection_tolerance: 1.0e-10}
outputs:
  every: 0.01
  bodies: all
  joints: all
  points:
    slider: {link: slider, xyz: [0, 0, 0]}
