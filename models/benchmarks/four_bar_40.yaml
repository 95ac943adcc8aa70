# IFToMM / UDC benchmark A02, the N four-bar mechanism with N = 40 (81 bars, four_bar_40.urdf by
# make_four_bar.py 40), started from the vertical position with the first crank tip B0 at
# xdot = +1 m/s (every crank at -1 rad/s; the couplers translate), gravity 9.81 in -y. It turns
# over for ever, passing the singular horizontal positions (DOF 1 -> N + 1) twice per turn.
# Reference: the parallelogram-branch closed form (make_references.py), B0 position and velocity.
model: four_bar_40.urdf
duration: 20.0
gravity: [0, -9.81, 0]
initial:
  joints: {A0: {velocity: -1.0}}
effects: [gravity]
solver: {method: mlp, integrator: dopri5, tolerance: 1.0e-9, step: 1.0e-3, projection_tolerance: 1.0e-10}
outputs:
  every: 0.05
  joints: all
  points:
    B0: {link: crank0, xyz: [0, 1, 0]}
reference:
  output: points
  columns: [B0.x, B0.y, B0.vx, B0.vy]
  file: four_bar_40_reference.csv
  source: "closed form on the parallelogram branch (models/benchmarks/make_references.py): theta = pi - 2 am(K + W t | k^2), energy integral of J theta'^2/2 + V(theta), J = (N+1)/3 + N, V = 9.81 ((N+1)/2 + N) cos(theta)"
