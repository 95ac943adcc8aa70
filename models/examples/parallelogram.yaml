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
render:
  enabled: true
  fps: 30
  width: 640
  height: 480
  camera: {mode: fixed, position: [1.0, 0.3, 5.5], target: [1.0, 0.3, 0.0], fov: 45}
  up: [0, 1, 0]
  ground_height: -0.3      # the checker plane z = -0.3 is a backdrop behind the xy-plane linkage
  overlay: {time: true, channel: crank_pivot.qd}
