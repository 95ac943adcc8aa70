# Andrews' squeezing mechanism (IFToMM benchmark A03; the Test Set for IVP Solvers, "andrews"),
# 0.03 s from the test set's consistent initial state (16+ digits), at rest, driven by the motor
# torque 0.033 N m on body 1 at O against the spring C-D; no gravity.
# Reference: the test set's solution at t = 0.03 s (subroutine andsoln of andrews.f, PSIDE with
# rtol = atol = 1e-14 on a Cray C90), the 7 angles = the 7 tree-joint coordinates (andrews.urdf).
model: andrews.urdf
duration: 0.03
gravity: [0, 0, 0]
initial:
  joints:
    beta: {position: -0.0617138900142764496358948458001}
    Theta: {position: 0.0}
    gamma: {position: 0.455279819163070380255912382449}
    Phi: {position: 0.222668390165885884674473185609}
    delta: {position: 0.487364979543842550225598953530}
    Omega: {position: -0.222668390165885884674473185609}
    epsilon: {position: 1.23054744454982119249735015568}
effects: [springs]
loads:
  - {joint: beta, effort: 0.033}
solver: {method: mlp, integrator: dopri5, tolerance: 1.0e-10, step: 1.0e-5, projection_tolerance: 1.0e-13}
outputs:
  every: 5.0e-4
  joints: [beta, Theta, gamma, Phi, delta, Omega, epsilon]
reference:
  output: joints
  columns: [beta.q, Theta.q, gamma.q, Phi.q, delta.q, Omega.q, epsilon.q]
  values:
    - [0.03, 15.81077119629904, -15.75637105984298, 0.04082224013073101, -0.5347301163226948, 0.5244099658805304, 0.5347301163226948, 1.048080741042263]
  source: "Test Set for IVP Solvers (Bari; archimede.uniba.it/~testset), problem andrews, andrews.f rev. 1.2 (2006), subroutine andsoln: y(1..7) = beta, Theta, gamma, Phi, delta, Omega, epsilon at t = 0.03 s (PSIDE, rtol = atol = 1e-14, Cray C90)"
