"""Tune a written radar controller's figures on training mazes: a grid of values, one episode a
maze each (the mover draw of ``MazeEnv.reset(seed=0)``), success, time-outs and collisions per
setting, best first.

Tune on training families only: maze seeds disjoint from every held-out set (the suite's and
``random:100@1000``); 20000 and up are used for nothing else. Each ``--set NAME=V1,V2`` is a
field of the controller's parameters (``guard.NAME`` for the mover guard's); the grid is their
product. One process: the episodes run one after the other.

    python scripts/tune_baselines.py --algo wall-follower-radar \\
        --mazes random:30@20000:movers=1 --mazes random:20@21000:cols=3:rows=3:movers=1 \\
        --set distance=0.35,0.4 --set guard.wait=4,8 [--steps 1000] [--out tune.json]
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import time
from collections.abc import Callable
from typing import Any

from neatnc_mj.algos.classical import dwa, radar
from neatnc_mj.task.episode import evaluate
from neatnc_mj.task.fitness import EPISODE_STEPS
from neatnc_mj.world.maze import Maze, reset_phases
from neatnc_mj.world.mazegen import maze_set

HELD_OUT = range(1000, 20000)
"""Maze seeds this script refuses: every held-out set lies below 20000."""

CONTROLLERS: dict[str, tuple[type, Callable[[Any, Maze], Any]]] = {
    "wall-follower-radar": (radar.WallParams, lambda p, m: radar.RadarWallFollower(p, "right")),
    "wall-follower-radar-left": (
        radar.WallParams,
        lambda p, m: radar.RadarWallFollower(p, "left"),
    ),
    "bug2-radar": (radar.Bug2Params, lambda p, m: radar.RadarBug2(p, "right")),
    "bug2-radar-left": (radar.Bug2Params, lambda p, m: radar.RadarBug2(p, "left")),
    "dwa": (dwa.DWAParams, lambda p, m: dwa.DWA(m, p)),
}


def with_values(params: Any, values: dict[str, float]) -> Any:
    """``params`` with ``values`` (``NAME`` or ``guard.NAME``) replaced."""
    top: dict[str, Any] = {}
    for k, v in values.items():
        if "." in k:
            sub, name = k.split(".", 1)
            inner = top.get(sub, getattr(params, sub))
            top[sub] = dataclasses.replace(inner, **{name: _typed(inner, name, v)})
        else:
            top[k] = _typed(params, k, v)
    return dataclasses.replace(params, **top)


def _typed(params: Any, name: str, v: float) -> Any:
    """``v`` as the type of the field ``name`` of ``params`` (an int field takes an int)."""
    if not hasattr(params, name):
        raise SystemExit(f"{type(params).__name__} has no field {name!r}")
    default = getattr(params, name)
    if isinstance(default, bool):
        return bool(v)
    return int(v) if isinstance(default, int) else v


def score(make: Callable[[Maze], Any], mazes: list[Maze], steps: int) -> dict[str, Any]:
    """Success, time-outs and collisions of one setting over ``mazes``."""
    out = {"success": 0, "timeout": 0, "collided": 0, "failed": []}
    for m in mazes:
        e = evaluate(m, [make(m)], "radar+pose", reset_phases(m, 0), max_steps=steps).summary(0)
        key = "success" if e["success"] else "collided" if e["collided"] else "timeout"
        out[key] += 1
        if key != "success":
            out["failed"].append(f"{m.name} {key}")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--algo", choices=sorted(CONTROLLERS), required=True)
    ap.add_argument("--mazes", action="append", required=True, help="a training maze set")
    ap.add_argument("--set", action="append", default=[], help="NAME=V1,V2,... (a grid axis)")
    ap.add_argument("--steps", type=int, default=EPISODE_STEPS, help="step limit (1000)")
    ap.add_argument("--out", help="the record (.json)")
    a = ap.parse_args()
    mazes = [m for spec in a.mazes for m in maze_set(spec)]
    for m in mazes:
        seed = int(m.name.split("@")[1].split(":")[0]) if "@" in m.name else -1
        if seed in HELD_OUT:
            raise SystemExit(f"{m.name}: a held-out seed (1000-19999); tune on 20000 and up")
    axes = []
    for s in a.set:
        name, _, vals = s.partition("=")
        axes.append([(name, float(v)) for v in vals.split(",")])
    params_cls, factory = CONTROLLERS[a.algo]
    rows = []
    for combo in itertools.product(*axes) if axes else [()]:
        p = with_values(params_cls(), dict(combo))
        t0 = time.perf_counter()
        r = score(lambda m, p=p: factory(p, m), mazes, a.steps)
        r.update(values=dict(combo), seconds=round(time.perf_counter() - t0, 1))
        rows.append(r)
        n = len(mazes)
        print(
            f"{dict(combo)}  success {r['success']}/{n}  timeouts {r['timeout']}  "
            f"collisions {r['collided']}  ({r['seconds']} s)",
            flush=True,
        )
    rows.sort(key=lambda r: -r["success"])
    if a.out:
        record = {"algo": a.algo, "mazes": a.mazes, "steps": a.steps, "rows": rows}
        with open(a.out, "w") as f:
            json.dump(record, f, indent=1)


if __name__ == "__main__":
    main()
