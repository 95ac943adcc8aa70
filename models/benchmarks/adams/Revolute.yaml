# ADAMS test_Revolute_Case01 (see README.md): a 4 m pendulum on a revolute joint about world y,
# released horizontal at rest; 5 s, output every 0.01 s as ADAMS's request files.
model: Revolute.urdf
duration: 5.0
gravity: [0, 0, -9.80665]
effects: [gravity]
solver: {method: mlp, integrator: dopri5, tolerance: 1.0e-10, step: 1.0e-3, projection_tolerance: 1.0e-12}
outputs:
  every: 0.01
  bodies: [pendulum]              # link frame = the CM marker's axes (Quat of REQUEST/04)
  points:
    cm: {link: pendulum, xyz: [2, 0, 0]}   # CM marker 0201 (Pos/Vel of REQUEST/01, 02)
  reactions: [revolute]
