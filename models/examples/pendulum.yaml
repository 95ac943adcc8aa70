# The pendulum released horizontal from rest, under gravity only: energy is conserved.
model: pendulum.urdf
duration: 10.0
effects: [gravity]
solver: {method: mlp, integrator: dopri5, tolerance: 1.0e-10, step: 1.0e-3, projection_tolerance: 1.0e-12}
outputs:
  every: 0.01
  bodies: all
  joints: all
  points:
    bob: {link: arm, xyz: [1, 0, 0]}
