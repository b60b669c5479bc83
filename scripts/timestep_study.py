"""Accuracy and cost of the physics timestep: 5 s straight at full command and turning on the
spot, for several dt, against dt = 0.002 s as the reference.

    python scripts/timestep_study.py
"""

from __future__ import annotations

import time

import numpy as np

from neatnc_mj.maze import Maze, Wall
from neatnc_mj.sim import Simulator

OPEN = Maze(
    name="open",
    size=(8.0, 6.0),
    walls=(Wall(0, 0, 8, 0.1),),
    start=(1.0, 3.0, 0.0),
    goal=(7.5, 5.5),
    goal_radius=0.2,
    see_zone=(7.0, 5.0, 8.0, 6.0),
)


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


if __name__ == "__main__":
    main()
