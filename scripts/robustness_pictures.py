"""Pictures of what a perturbation does to a controller: its paths at nominal and perturbed, and
the video of one perturbed episode that fails (docs/robustness.md).

    python scripts/robustness_pictures.py RUN --perturb delay=3 --episodes 6 --png paths.png \
        [--mp4 fail.mp4]

RUN is a run folder (evolution or classical) or a classical controller as NAME@MAZE; episode p
meets the movers and perturbations of ``MazeEnv.reset(seed=SEED + p)``, as in
``neatnc robustness``.
"""

from __future__ import annotations

import argparse
import copy
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from neatnc_mj.algos import registry as algorithms
from neatnc_mj.physics.perturb import parse_perturb, reset_seed  # noqa: E402
from neatnc_mj.world.maze import reset_phases  # noqa: E402
from neatnc_mj.world.mazegen import resolve_maze  # noqa: E402


def episode(target: str, seed: int, perturb: str | None):
    """One recorded episode: (maze, EpisodeResult)."""
    from neatnc_mj.algos import load_run

    if "@" in target:
        from neatnc_mj.algos.classical.baseline import drive

        algo, name = target.split("@")
        maze = resolve_maze(name)
        return maze, drive(algo, maze, seed, record=True, perturb=perturb)
    from neatnc_mj.algos.neat.evaluator import evaluate_nets

    info = load_run(target)
    spec, maze = info.spec, info.maze
    if algorithms.get(spec["algo"]).family != "neat":
        raise SystemExit(f"{target}: evolution runs and classical controllers only")
    opts = {"cells": spec["cells"], "radar_range": float(spec["radar_range"])}
    if perturb:
        opts |= {"perturb": perturb, "perturb_seed": reset_seed(len(maze.movers), seed)}
    net = copy.deepcopy(info.winner["net"])
    return maze, evaluate_nets(maze, spec["algo"], [net], reset_phases(maze, seed), [0], opts)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("target", help="run folder, or NAME@MAZE for a classical controller")
    p.add_argument("--perturb", required=True)
    p.add_argument("--episodes", type=int, default=6)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--png", required=True)
    p.add_argument("--mp4", help="the video of the first perturbed episode that fails")
    args = p.parse_args()
    from neatnc_mj.viz.mazeplot import grid_png

    spec = parse_perturb(args.perturb).spec
    items, failed = [], None
    for label, pert in (("nominal", None), (spec, spec)):
        paths, wins, maze = [], 0, None
        for k in range(args.episodes):
            maze, res = episode(args.target, args.seed + k, pert)
            paths.append(np.asarray(res.traces[0].poses)[:, :2])
            wins += bool(res.arrived[0])
            if pert is not None and not res.arrived[0] and failed is None:
                failed = (maze, res.traces[0], args.seed + k)
        items.append((maze, paths, f"{label[:40]}: {wins}/{args.episodes}"))
        print(f"{label}: {wins}/{args.episodes} arrived")
    print(grid_png(items, args.png, cols=2))
    if args.mp4 and failed is not None:
        from neatnc_mj.viz.render import render_video

        maze, trace, seed = failed
        render_video(maze, trace, args.mp4, width=480, height=360)
        print(f"{args.mp4} (episode seed {seed})")


if __name__ == "__main__":
    main()
