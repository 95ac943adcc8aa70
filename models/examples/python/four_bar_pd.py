#!/usr/bin/env python3
"""The four-bar (../four_bar.urdf) with its crank held by a PD controller through Simulation.

The scene starts the crank turning at 2 rad/s under gravity; from t = 0 a PD loop at 1 kHz (the
effort set, then held for 1 ms with advance_to) brings it to rest at 1 rad. What is left of the
error at rest is the crank torque that holds the linkage against gravity, divided by kp.
Run from this folder:  PYTHONPATH=../../../build/python python3 four_bar_pd.py
"""
import loopsim

scene = loopsim.load("../four_bar.yaml", overrides=["duration=4"])
sim = loopsim.Simulation(scene)
sim.start()

target, kp, kd, dt = 1.0, 400.0, 40.0, 1e-3  # rad, N m/rad, N m s/rad, s

print(f"{'t [s]':>6} {'crank [rad]':>12} {'rate [rad/s]':>13} {'effort [N m]':>13}")
k = 0
while sim.time < scene.duration - 1e-12:
    angle, rate = sim.joint_position("crank_pivot"), sim.joint_velocity("crank_pivot")
    effort = kp * (target - angle) - kd * rate
    sim.set_joint_effort("crank_pivot", effort)
    if k % 250 == 0:
        print(f"{sim.time:6.2f} {angle:12.5f} {rate:13.5f} {effort:13.3f}")
    k += 1
    if not sim.advance_to(min(k * dt, scene.duration)):
        raise SystemExit(f"the run failed: {sim.result['failure']}")
angle, rate = sim.joint_position("crank_pivot"), sim.joint_velocity("crank_pivot")
stats = sim.finish()["stats"]
print(f"at t = {sim.time:.1f} s the crank is at {angle:.5f} rad ({angle - target:+.2e} from the target, "
      f"the torque against gravity / kp), rate {rate:.2e} rad/s; {stats['steps']} steps, "
      f"{stats['cpu_time_s']:.2f} s CPU, max constraint violation {stats['max_position_violation']:.1e}")
