"""How the robot meets the mover: the geometry of every held-out episode that ends on it.

For each run folder given, its winner drives the 100 held-out mazes with their mover (the
evaluation's episodes: seed 0's mover phases) with the episode recorded; an episode that ends in
a collision with the robot's centre within reach of the mover's (robot radius + mover radius +
5 cm) is a hit by the mover. At the hit the script measures, in the robot's frame, where the
mover touched (ahead: within 45 degrees of the heading, behind: beyond 135, else the side), which
of the two closed the gap (the robot's speed towards the mover against the mover's towards the
robot over the last step), the robot's speed, and for how many control steps the mover had been
in the border cells' reach (1 m) before it touched:

    python docs/generalization/scripts/mover_hits.py runs/gen/neat-nc-geo-s4 runs/gen/neat-nc-geo-s1
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
from collections import Counter
from pathlib import Path

import numpy as np

from neatnc_mj.algos import load_run
from neatnc_mj.algos.neat.evaluator import evaluate_nets
from neatnc_mj.studies.evaluate import episode_phases
from neatnc_mj.world.mazegen import maze_set
from neatnc_mj.world.robot import RADIUS, V_MAX

HELD = "random:100@1000:movers=1"
REACH = 1.0
"""The border cells' reach (m)."""


def hit_geometry(poses: np.ndarray, movers: np.ndarray, mover_r: float) -> dict | None:
    """The hit's numbers from an episode's recorded poses (steps, 3) and mover centres
    (steps, 2), or None if it did not end on the mover."""
    p, m = poses[-1, :2], movers[-1]
    if np.hypot(*(m - p)) > RADIUS + mover_r + 0.05 or len(poses) < 3:
        return None
    u = (m - p) / np.hypot(*(m - p))
    heading = poses[-2, 2]
    bearing = math.degrees(math.atan2(u[1], u[0]) - heading)
    bearing = (bearing + 180.0) % 360.0 - 180.0
    side = "ahead" if abs(bearing) <= 45 else ("behind" if abs(bearing) >= 135 else "side")
    v_robot = (poses[-1, :2] - poses[-2, :2]) / 0.1
    v_mover = (movers[-1] - movers[-2]) / 0.1
    near = np.hypot(*(movers - poses[:, :2]).T) <= REACH + mover_r
    seen = 0
    for flag in near[::-1]:
        if not flag:
            break
        seen += 1
    return {
        "side": side,
        "robot_closing": float(v_robot @ u),
        "mover_closing": float(-(v_mover @ u)),
        "speed": float(np.hypot(*v_robot)),
        "seen_steps": seen,
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", type=Path)
    p.add_argument("--out", type=Path, help="write every hit's numbers to this JSON file")
    a = p.parse_args()
    mazes = maze_set(HELD)
    hits, episodes = [], 0
    for run in a.runs:
        info = load_run(run)
        spec = info.spec
        options = {"cells": spec["cells"], "radar_range": float(spec["radar_range"])}
        if spec.get("fitness", "paper") != "paper":
            options["fitness"] = spec["fitness"]
        for maze in mazes:
            res = evaluate_nets(
                maze, spec["algo"], [info.winner["net"]], episode_phases(maze, 0), (0,), options
            )
            episodes += 1
            if not res.collided[0]:
                continue
            tr = res.traces[0]
            movers = np.asarray(tr.movers)[:, 0, :]
            got = hit_geometry(np.asarray(tr.poses), movers, maze.movers[0].radius)
            if got is not None:
                hits.append({"run": str(run), "maze": maze.name, **got})
    print(f"{len(hits)} of {episodes} episodes end on the mover ({len(a.runs)} run(s))")
    if not hits:
        return
    sides = Counter(h["side"] for h in hits)
    print("where it touched (robot's frame):", ", ".join(f"{k} {v}" for k, v in sides.items()))
    robot_led = sum(h["robot_closing"] > h["mover_closing"] for h in hits)
    print(
        f"closed by the robot's own motion more than the mover's: {robot_led} of {len(hits)}; "
        f"robot at under a third of top speed: "
        f"{sum(h['speed'] < V_MAX / 3 for h in hits)}"
    )
    print(
        "median robot speed towards the mover "
        f"{statistics.median(h['robot_closing'] for h in hits):.2f} m/s, mover towards the robot "
        f"{statistics.median(h['mover_closing'] for h in hits):.2f} m/s, robot speed "
        f"{statistics.median(h['speed'] for h in hits):.2f} m/s"
    )
    seen = [h["seen_steps"] for h in hits]
    print(
        f"steps the mover had been within {REACH} m before the hit: median "
        f"{statistics.median(seen):.0f}, quartiles {np.percentile(seen, 25):.0f}-"
        f"{np.percentile(seen, 75):.0f}"
    )
    if a.out:
        a.out.write_text(json.dumps(hits, indent=1))


if __name__ == "__main__":
    main()
