# The parallelogram four-bar turning over under gravity: started upright with the crank at
# 4 rad/s, it goes round and round, through the singular collinear position twice per turn. The
# coupler must stay parallel to the ground (the parallelogram branch) all the way.
model: parallelogram.urdf
duration: 10.0
gravity: [0, -9.81, 0]
initial:
  joints: {crank_pivot: {velocity: 4.0}}
effects: [gravity]
solver: {method: mlp, integrator: dopri5, tolerance: 1.0e-9, step: 1.0e-3, projection_tolerance: 1.0e-10}
outputs:
  every: 0.01
  bodies: all
  joints: all
