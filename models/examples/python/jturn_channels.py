#!/usr/bin/env python3
"""The J-turn of the full vehicle (../../scenes/jturn.yaml), stepped from Python, with its channels.

Every 10 ms of simulated time the vehicle channels (those of channels.csv) are read at the current
state; at the end yaw rate, lateral acceleration and roll are plotted to jturn_channels.png with
matplotlib when it is installed (Debian: python3-matplotlib), else printed as a table.
Run from this folder:  PYTHONPATH=../../../build/python python3 jturn_channels.py [PLOT.png]
"""
import sys

import loopsim

plot_file = sys.argv[1] if len(sys.argv) > 1 else "jturn_channels.png"

scene = loopsim.load("../../scenes/jturn.yaml", overrides=["render.enabled=false"])
sim = loopsim.Simulation(scene)
sim.start()  # the static equilibrium at the design height, then 80 km/h
names = ["yaw_rate_deg_s", "lateral_acceleration_m_s2", "roll_deg"]
rows = []
k = 0
while True:
    c = sim.channels()
    rows.append([c["t"]] + [c[n] for n in names])
    if sim.time >= scene.duration - 1e-12:
        break
    k += 1
    if not sim.advance_to(min(k * 0.01, scene.duration)):
        raise SystemExit(f"the run failed: {sim.result['failure']}")
stats = sim.finish()["stats"]
last = rows[-1]
print(f"J-turn to t = {last[0]:.2f} s: yaw rate {last[1]:.2f} deg/s, lateral acceleration {last[2]:.2f} m/s^2, "
      f"roll {last[3]:.2f} deg ({stats['steps']} steps, {stats['cpu_time_s']:.2f} s CPU)")
try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed (Debian: python3-matplotlib): the channels every 0.5 s instead of a plot")
    print(f"{'t [s]':>6} {'yaw rate [deg/s]':>17} {'a_y [m/s^2]':>12} {'roll [deg]':>11}")
    for r in rows[::50]:
        print(f"{r[0]:6.2f} {r[1]:17.3f} {r[2]:12.3f} {r[3]:11.3f}")
else:
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 8))
    t = [r[0] for r in rows]
    for i, (ax, label) in enumerate(zip(axes, ["yaw rate [deg/s]", "lateral acceleration [m/s^2]", "roll [deg]"])):
        ax.plot(t, [r[i + 1] for r in rows])
        ax.set_ylabel(label)
        ax.grid(True)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("J-turn, 80 km/h, 45 deg handwheel step")
    fig.savefig(plot_file, dpi=100)
    print(f"plot: {plot_file}")
