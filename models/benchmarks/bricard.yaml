# IFToMM benchmark A04, the Bricard mechanism under gravity (9.81 in -y), 10 s, released at rest in
# the cube configuration (as Exudyn and MBS-BOS do). The cube is not an equilibrium: the linkage
# folds (P0 turns to pi at t = 2.5 s) and comes back, a 5 s swing between two turning points.
# Reference: none published that could be obtained; energy is conserved (no dissipation).
model: bricard.urdf
duration: 10.0
gravity: [0, -9.81, 0]
effects: [gravity]
solver: {method: mlp, integrator: dopri5, tolerance: 1.0e-9, step: 1.0e-3, projection_tolerance: 1.0e-10}
outputs:
  every: 0.01
  joints: all
  points:
    P3: {link: rod3, xyz: [0, 0, 0]}
