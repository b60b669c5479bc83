"""Accuracy and cost of the physics timestep: 5 s straight at full command and turning on the
spot, for several dt, against dt = 0.002 s as the reference; then the start-up of the robot at
dt = 0.01 s: a full command from rest, its rise time, overshoot and wheel slip.

    python scripts/timestep_study.py
"""

from __future__ import annotations

import time

import numpy as np

from neatnc_mj.physics.simulator import Simulator
from neatnc_mj.studies.dynamics import OPEN, from_rest
from neatnc_mj.world.robot import OMEGA_MAX, V_MAX


def measure(dt: float) -> tuple[float, float, float]:
    with Simulator(OPEN, 1, timestep=dt) as sim:
        sim.reset()
        t0 = time.perf_counter()
        for _ in range(50):
            s = sim.step(np.array([[0.0, 1.0]]))
        cost = (time.perf_counter() - t0) / 50
        dist = s.pose[0, 0] - 1.0
        sim.reset()
        heads = [sim.step(np.array([[1.0, -1.0]])).pose[0, 2] for _ in range(30)]
        rate = float(np.diff(np.unwrap(heads))[-10:].mean() / 0.1)
    return dist, rate, cost


def main() -> None:
    ref_d, ref_w, _ = measure(0.002)
    print("   dt (s)   substeps   straight 5 s (m)   err     yaw rate (rad/s)   err   us/step")
    for dt in (0.002, 0.005, 0.01, 0.02, 0.025, 0.05):
        d, w, c = measure(dt)
        print(
            f"{dt:9.3f} {round(0.1 / dt):10d} {d:18.4f} {100 * (d - ref_d) / ref_d:+6.2f}% "
            f"{w:18.4f} {100 * (w - ref_w) / ref_w:+6.2f}% {c * 1e6:8.0f}"
        )
    print("\nstart-up from rest at dt 0.01 s (full command; slip: a wheel's contact point)")
    print("  command        target   peak     overshoot  90% after  final    slip (mm/s)")
    for label, v, w in (("straight", V_MAX, 0.0), ("spin", 0.0, OMEGA_MAX)):
        r = from_rest(v, w)
        x, target = (r.speed, V_MAX) if v else (r.yaw_rate, OMEGA_MAX)
        print(
            f"  {label:12s} {target:7.3f} {x.max():8.4f} {100 * (x.max() / target - 1):+9.2f}% "
            f"{r.rise(x, target):8.2f} s {x[-1]:8.4f} {1000 * r.slip:10.1f}"
        )


if __name__ == "__main__":
    main()
