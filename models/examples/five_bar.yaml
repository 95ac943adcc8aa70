# The five-bar of five_bar/ (an Extended URDF: the tree and its loop sidecar) released from rest
# under gravity in its plane.
model: five_bar/robot.urdf
loops: five_bar/robot.yaml
duration: 2.0
gravity: [0, -9.81, 0]
effects: [gravity]
solver: {method: mlp, integrator: dopri5, tolerance: 1.0e-8, projection_tolerance: 1.0e-10}
outputs:
  every: 0.01
  bodies: all
  joints: all
render: {enabled: false}
