# IFToMM benchmark A05, the stiff flyball governor (flyball.urdf), 10 s: the free shaft started at
# 2 pi rad/s with everything co-rotating (the rods and the slider are its children: zero relative
# rates), rods at 30 deg below horizontal, slider at s = 0.5 m, gravity 9.81 in -z. The spring
# modes (eigenvalues down to about -8e3 1/s) limit explicit integrators to h below ~2.5e-4 s: the
# L-stable SDIRK takes 2e-3 s. Reference: none obtained (README.md); outputs s (joints.csv s.q).
model: flyball.urdf
duration: 10.0
gravity: [0, 0, -9.81]
initial:
  joints:
    shaft: {velocity: 6.283185307179586}
    s: {position: 0.5}
effects: [gravity, springs, dampers]
solver: {method: mlp, integrator: implicit, step: 2.0e-3, projection_tolerance: 1.0e-10}
outputs:
  every: 0.01
  joints: all
  points:
    mass_A: {link: mass_A, xyz: [0, 0, 0]}
