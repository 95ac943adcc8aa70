# Every key a scene may have (tests/parse/test_scene.cpp checks the lines below).
model: ../../../models/examples/four_bar.urdf
duration: 10.0
gravity: [0, -9.81, 0]
initial:
  joints:
    crank: {position: 0.5, velocity: -1.0}
    rocker: {velocity: 2}
  hold: [crank]
effects: [gravity, springs]
loads:
  - {joint: crank, effort: 0.033}
  - joint: j2
    table: [[0, 0], [1, 2.5], [2.5, -1]]
solver:
  method: lp
  integrator: rk4
  linear: schur
  tolerance: 1.0e-6
  step: 2.0e-3
  max_step: 0.01
  projection_tolerance: 1.0e-12
  max_projection_iterations: 40
  baumgarte_alpha: 5
  baumgarte_beta: 6
outputs:
  every: 0.05
  bodies: all
  joints: [crank, rocker]
  points:
    B0: {link: crank, xyz: [0, 1, 0]}
    tip:
      link: rocker
render:
  enabled: true
  width: 640
  camera:
    position: [1, 2, 3]
    target: [0, 0, 0.5]
  camera.fov: 30
