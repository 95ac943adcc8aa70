# The crank-rocker four-bar falling under gravity from its zero pose with the crank turning at
# 2 rad/s: the coupler passes through the configurations where the rocker reverses. Conservative.
model: four_bar.urdf
duration: 10.0
gravity: [0, -9.81, 0]
initial:
  joints: {crank_pivot: {velocity: 2.0}}
effects: [gravity]
solver: {method: mlp, integrator: dopri5, tolerance: 1.0e-9, step: 1.0e-3, projection_tolerance: 1.0e-10}
outputs:
  every: 0.01
  bodies: all
  joints: all
  points:
    C: {link: coupler, xyz: [3, 3, 0]}
