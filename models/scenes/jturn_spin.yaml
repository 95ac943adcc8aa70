# The J-turn of jturn.yaml on spinning wheels: vehicle_spin.urdf, the 18-body model with its four
# wheels as bodies on revolute spin joints (22 bodies, 118 rows, 14 DOF with the rack driven). The
# tyres see the longitudinal slip of their wheels, the speed controller drives the rear wheels with
# a torque, and `tires.brake_torque_n_m` (a table of the total brake torque) can brake all four.
# Everything else as jturn.yaml: 80 km/h, a 45° handwheel ramp over 0.2 s from t = 2.0 s.
model: ../vehicle/vehicle_spin.urdf
duration: 6.0
effects: [gravity, springs, dampers, bumpstops, antiroll, tires, steering, speed_control]
vehicle:
  chassis: chassis
tires:
  model: fiala
steering:
  driver: steering
  ratio: 16                       # handwheel : road wheel [A] (vehicle-data.md §7)
  linkage_gain_deg_per_mm: -0.2729  # mean road-wheel angle per rack travel [D]; at the static ride height (tests/vehicle)
  handwheel_deg: [[0.0, 0.0], [2.0, 0.0], [2.2, 45.0]]
speed_control:
  speed_km_h: 80
  kp: 2.0
  ki: 1.0
  driven: [rl, rr]
equilibrium:
  enabled: true
initial:
  velocity: [22.2222222222, 0, 0]
solver:
  method: mlp
  integrator: dopri5
  tolerance: 1.0e-6
  projection_tolerance: 1.0e-8
outputs:
  every: 0.01
  channels: true
  bodies: all
render:
  enabled: true
  fps: 30
  width: 960
  height: 540
  camera: {mode: follow, link: chassis, offset: [-6.5, 4.5, 2.6], fov: 45}
  overlay: {time: true}
