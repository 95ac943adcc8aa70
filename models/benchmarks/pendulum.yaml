# IFToMM / UDC benchmark A01: the simple pendulum released at rest from the horizontal, P1 = (1, 0),
# gravity 9.81 in -y. The UDC specification runs 2000 s (about 845 periods; tests/benchmarks/
# test_iftomm.cpp runs it, `--set duration=2000` here); the IFToMM-site codes run 10 s, the default.
# Reference: the closed form in Jacobi elliptic functions (make_references.py).
model: pendulum.urdf
duration: 10.0
gravity: [0, -9.81, 0]
effects: [gravity]
solver: {method: mlp, integrator: dopri5, tolerance: 1.0e-10, step: 1.0e-3, projection_tolerance: 1.0e-12}
outputs:
  every: 0.01
  joints: all
  points:
    P1: {link: rod, xyz: [1, 0, 0]}
reference:
  output: points
  columns: [P1.x, P1.y]
  file: pendulum_reference.csv
  source: "closed form (Jacobi elliptic functions by the AGM, models/benchmarks/make_references.py): sin(phi/2) = k sn(K - sqrt(g/l) t | 1/2), k = sin(45 deg)"
