"""Robustness curves: success against the level of one kind of perturbation, with intervals.

Each controller (a run's winner in its own maze, or a classical controller in the mazes asked
for) drives ``episodes`` episodes at each level; episode ``seed + p`` draws its movers and its
perturbations as ``MazeEnv.reset(seed=seed + p)`` does, the same for every controller and every
level (common random numbers). A curve pools the runs of one algorithm in one maze: its
successes over its episodes, with an exact 95% interval. The record is written after every
point, and a second call with the same question goes on from the points it holds.
"""

from __future__ import annotations

import json
import multiprocessing as mp
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from neatnc_mj.core.errors import NeatncError
from neatnc_mj.core.signals import default_sigterm_while_forking, worker_signals
from neatnc_mj.physics.perturb import level_spec, parse_perturb


class RobustnessError(NeatncError, ValueError):
    """A bad request for a robustness curve."""


@dataclass(frozen=True)
class Target:
    """One controller in one maze: a run folder (its own maze), or a classical controller."""

    algo: str
    maze: str
    run: str | None = None
    cells: str | None = None
    trained: str | None = None
    """The perturbations the run trained under (its curve is apart from the nominal runs')."""
    episodes: int = 1
    """Episodes per generation the run trained with (``RunSpec.episodes_per_generation``)."""

    @property
    def key(self) -> str:
        return self.run if self.run is not None else f"{self.algo}@{self.maze}"

    @property
    def label(self) -> str:
        """What the curves group by: the algorithm, marked if it trained perturbed."""
        if self.trained is None:
            return self.algo
        return f"{self.algo} (randomised{f', {self.episodes} ep/gen' if self.episodes > 1 else ''})"


def targets(runs: Sequence[str], algos: Sequence[str], mazes: Sequence[str]) -> list[Target]:
    """The controllers of a curve request: every run folder in its own maze, and every classical
    controller of ``algos`` in every maze of ``mazes`` (a one-line error for a bad one)."""
    from neatnc_mj.algos import controller_info, load_run

    out = []
    for r in runs:
        info = load_run(r)
        if info.spec.get("train_mazes"):
            raise RobustnessError(f"{r}: a multi-maze run; a curve is of a run in its own maze")
        trained = info.spec.get("perturb") or None
        k = int(info.spec.get("episodes_per_generation", 1))
        out.append(Target(info.spec["algo"], info.maze.name, str(r), trained=trained, episodes=k))
    if algos and not mazes:
        raise RobustnessError("--algo needs --mazes: the mazes the classical controllers drive in")
    for a in algos:
        controller_info(a)  # an unknown name fails here, before anything runs
        out += [Target(a, m) for m in mazes]
    if not out:
        raise RobustnessError("give run folders, or --algo NAME with --mazes")
    return out


def _point(args: tuple[Target, str, float, int, int]) -> dict[str, Any]:
    """One controller at one level: its ``episodes`` episodes' summary."""
    from neatnc_mj.algos import controller_info, load_run
    from neatnc_mj.studies.evaluate import evaluate_run
    from neatnc_mj.world.mazegen import resolve_maze

    t, kind, level, episodes, seed = args
    if t.run is not None:
        info = load_run(t.run)
        maze = info.maze
    else:
        info, maze = controller_info(t.algo, t.cells), resolve_maze(t.maze)
    spec = level_spec(kind, level)
    rec = evaluate_run(info, [maze], episodes, seed, perturb=spec)
    o = rec["overall"]
    return {
        "target": t.key,
        "algo": t.label,
        **({"trained_under": t.trained} if t.trained else {}),
        "maze": maze.name,
        "level": level,
        "perturb": spec,
        "episodes": o["episodes"],
        "successes": o["successes"],
        "mean_fitness": o["mean_fitness"],
        "collisions": sum(e["collided"] for m in rec["per_maze"] for e in m["runs"]),
    }


def curves(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (algorithm, maze, level): the pooled successes, the rate and its exact interval."""
    from neatnc_mj.studies.evaluate import success_interval

    pooled: dict[tuple[str, str, float], list[int]] = {}
    for r in rows:
        k = (r["algo"], r["maze"], r["level"])
        acc = pooled.setdefault(k, [0, 0, 0])
        acc[0] += r["successes"]
        acc[1] += r["episodes"]
        acc[2] += 1
    out = []
    for (algo, maze, level), (k, n, runs) in sorted(pooled.items()):
        lo, hi = success_interval(k, n)
        out.append(
            {
                "algo": algo,
                "maze": maze,
                "level": level,
                "controllers": runs,
                "successes": k,
                "episodes": n,
                "success_rate": k / n,
                "ci95": [lo, hi],
            }
        )
    return out


def robustness(
    found: Sequence[Target],
    kind: str,
    levels: Sequence[float],
    out: Path,
    *,
    episodes: int = 10,
    seed: int = 0,
    workers: int = 1,
    on_point: Callable[[], None] | None = None,
) -> dict[str, Any]:
    """Measure every controller of ``found`` at every level of ``kind``; write and return the
    record (``out``, JSON: the question, a row per controller and level, and the curves)."""
    from neatnc_mj.core.io import write_json

    if episodes < 1:
        raise RobustnessError(f"--episodes must be at least 1, got {episodes}")
    if not levels:
        raise RobustnessError("--levels needs at least one level")
    specs = [level_spec(kind, x) for x in levels]  # a bad kind or level fails here
    for s in specs:
        parse_perturb(s)
    question = {"kind": kind, "episodes": episodes, "seed": seed}
    rows: list[dict[str, Any]] = []
    if out.is_file():  # go on from what an interrupted call wrote
        try:
            old = json.loads(out.read_text())
        except (OSError, ValueError) as e:
            msg = f"{out} is unreadable ({e}): remove it or give another --out"
            raise RobustnessError(msg) from None
        if {k: old.get(k) for k in question} != question:
            raise RobustnessError(
                f"{out} holds another question ({', '.join(f'{k} {old.get(k)}' for k in question)})"
                ": give another --out"
            )
        rows = [r for r in old.get("rows", []) if isinstance(r, dict)]
    done = {(r.get("target"), r.get("level")) for r in rows}
    todo = [(t, kind, float(x), episodes, seed) for t in found for x in levels]
    todo = [a for a in todo if (a[0].key, a[2]) not in done]

    def record() -> dict[str, Any]:
        keep = {(t.key, float(x)) for t in found for x in levels}
        mine = [r for r in rows if (r["target"], r["level"]) in keep]
        return {**question, "levels": [float(x) for x in levels], "specs": specs, "rows": mine,
                "curves": curves(mine)}  # fmt: skip

    pool = None
    if workers > 1 and len(todo) > 1:
        with default_sigterm_while_forking():  # workers leave SIGTERM and Ctrl-C to this one
            pool = mp.get_context("fork").Pool(workers, initializer=worker_signals)
    try:
        results = pool.imap(_point, todo) if pool is not None else map(_point, todo)
        for row in results:
            rows.append(row)
            write_json(out, record())
            if on_point is not None:
                on_point()
    finally:
        if pool is not None:
            pool.terminate()
            pool.join()
    rec = record()
    write_json(out, rec)
    return rec


def plot(rec: dict[str, Any], png: str | Path) -> Path:
    """One panel per maze: success rate against level, a line per algorithm, 95% bands."""
    from neatnc_mj.viz.plots import new_figure, save_png
    from neatnc_mj.world.maze import PAPER_MAZES

    order = list(PAPER_MAZES)
    mazes = sorted(
        {c["maze"] for c in rec["curves"]},
        key=lambda m: (m not in order, order.index(m) if m in order else 0, m),
    )
    algos = sorted({c["algo"] for c in rec["curves"]})
    colour = {a: f"C{i % 10}" for i, a in enumerate(algos)}  # one colour per controller
    fig = new_figure(3.6 * len(mazes), 3.0)
    axes = fig.subplots(1, len(mazes), squeeze=False)[0]
    for ax, maze in zip(axes, mazes, strict=True):
        for algo in algos:
            pts = [c for c in rec["curves"] if c["maze"] == maze and c["algo"] == algo]
            if not pts:
                continue
            x = np.array([c["level"] for c in pts])
            y = np.array([c["success_rate"] for c in pts])
            lo, hi = np.array([c["ci95"] for c in pts]).T
            label = f"{algo} ({pts[0]['controllers']})"
            ax.plot(x, y, marker="o", color=colour[algo], label=label)
            ax.fill_between(x, lo, hi, color=colour[algo], alpha=0.15)
        ax.set_title(maze)
        ax.set_xlabel(rec["kind"])
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("success rate (95% CI)")
    for ax in axes:
        ax.legend(fontsize=7, loc="lower left")
    return save_png(fig, png)
