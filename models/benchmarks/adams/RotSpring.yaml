# ADAMS RotSpring_Case01 (see README.md): the revolute pendulum with a torsional spring-damper
# (k = 200 N·m/rad, c = 10 N·m·s/rad) about the joint axis, released horizontal at rest; it settles
# at θ = 0.0978 rad.
model: RotSpring.urdf
duration: 5.0
gravity: [0, 0, -9.80665]
effects: [gravity, springs, joint_damping]
solver: {method: mlp, integrator: dopri5, tolerance: 1.0e-10, step: 1.0e-3, projection_tolerance: 1.0e-12}
outputs:
  every: 0.01
  bodies: [pendulum]
  points:
    cm: {link: pendulum, xyz: [2, 0, 0]}
  joints: [revolute]
  reactions: [revolute]
