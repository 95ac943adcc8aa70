# ADAMS test_Spherical_Case01 (see README.md): the 4 m pendulum on a spherical joint, released
# horizontal at rest (it swings in the x-z plane).
model: Spherical.urdf
duration: 5.0
gravity: [0, 0, -9.80665]
effects: [gravity]
solver: {method: mlp, integrator: dopri5, tolerance: 1.0e-10, step: 1.0e-3, projection_tolerance: 1.0e-12}
outputs:
  every: 0.01
  bodies: [pendulum]
  points:
    cm: {link: pendulum, xyz: [0, 0, 0]}
  reactions: [spherical]
