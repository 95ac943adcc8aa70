# ADAMS TranSpring_Case01 (see README.md): a body on a zero-length spring-damper (k = 10 N/m,
# c = 0.5 N·s/m) to the origin, dropped from the origin at rest.
model: TransSpring.urdf
duration: 5.0
gravity: [0, 0, -9.80665]
effects: [gravity, springs, dampers]
solver: {method: mlp, integrator: dopri5, tolerance: 1.0e-10, step: 1.0e-3, projection_tolerance: 1.0e-12}
outputs:
  every: 0.01
  bodies: [pendulum]
  points:
    cm: {link: pendulum, xyz: [0, 0, 0]}
