"""A finished evolution run read back: its winner loaded (from JSON, nothing unpickled unless
trusted) and re-run in its own episodes, checked against its stored fitness."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from neatnc_mj.algos.neat.config import EvolveError
from neatnc_mj.algos.neat.evaluator import evaluate_nets, mean_result
from neatnc_mj.algos.neat.spec import RunSpec
from neatnc_mj.algos.neat.state import _read_run, generation_phases, train_set
from neatnc_mj.runs.folder import RunFolder
from neatnc_mj.runs.provenance import version_note
from neatnc_mj.task.episode import with_perturb_seed
from neatnc_mj.task.limits import episode_options


def _count(x: Any) -> bool:
    return isinstance(x, int) and not isinstance(x, bool) and x >= 0


def load_winner(run: str | Path) -> dict[str, Any]:
    """A finished run's winner without unpickling anything: its network from ``winner.json``,
    its fitness and generation, and the mover phases it was scored with (``stats.json``)."""
    from neatnc_mj.algos.neat.netjson import load_net

    out = Path(run)
    spec, maze = _read_run(out)
    net, meta = load_net(RunFolder(out).winner_json)
    gen, fit = meta.get("generation"), meta.get("fitness")
    if not _count(gen) or isinstance(fit, bool) or not isinstance(fit, (int, float)):
        raise EvolveError(
            f"{RunFolder(out).winner_json} does not say the winner's fitness and generation"
        )
    if not math.isfinite(fit):
        raise EvolveError(
            f"{RunFolder(out).winner_json}: the winner's fitness is {fit!r}, not a number"
        )
    stats = RunFolder(out).read_stats()
    w = {"net": net, "fitness": float(meta["fitness"]), "generation": gen}
    streamed = spec.train_stream is not None
    if spec.train_mazes or streamed or spec.episodes_per_generation > 1:  # its K mazes, phases
        by_name = {m.name: m for m in train_set(out)} if spec.train_mazes else {maze.name: maze}
        if streamed:  # the stream's mazes are made again from their names
            from neatnc_mj.world.mazegen import generated

            st = stats[gen] if gen < len(stats) else {}
            by_name |= {n: generated(n) for n in st.get("mazes", [])}
        if spec.curriculum_mazes:  # the winner may come from a curriculum generation
            by_name |= {m.name: m for m in train_set(out, RunFolder.CURRICULUM)}
        st = stats[gen] if gen < len(stats) else {}
        if "mazes" not in st or any(n not in by_name for n in st["mazes"]):
            raise EvolveError(f"{RunFolder(out).stats} does not say the winner's mazes")
        w["mazes"] = [by_name[n] for n in st["mazes"]]
        w["phases"] = [np.asarray(ph, dtype=np.float64) for ph in st["phases"]]
        w["perturb_seeds"] = _perturb_seeds(out, spec, st, len(w["mazes"]))
        return w
    w["perturb_seeds"] = _perturb_seeds(out, spec, stats[gen] if gen < len(stats) else {}, 1)
    if gen < len(stats) and "phases" in stats[gen]:
        w["phases"] = np.asarray(stats[gen]["phases"], dtype=np.float64)
    else:  # a run from before the phases were recorded: drawn again from the seed
        w["phases"] = generation_phases(spec.seed, len(maze.movers), gen)
    return w


def _perturb_seeds(out: Path, spec: RunSpec, st: dict[str, Any], n: int) -> list[int | None]:
    """The perturbation seeds of a perturbed run's generation (``[None] * n`` for a nominal
    run), checked to be ``n`` whole numbers."""
    if not spec.perturb:
        return [None] * n
    seeds = st.get("perturb_seeds")
    if (
        not isinstance(seeds, list)
        or len(seeds) != n
        or not all(isinstance(x, int) and not isinstance(x, bool) and 0 <= x < 2**63 for x in seeds)
    ):
        raise EvolveError(f"{RunFolder(out).stats} does not say the winner's perturbation seeds")
    return seeds


def replay(run: str | Path) -> dict[str, Any]:
    """Re-run a finished run's winner in its world, with the movers it was scored with."""
    out = Path(run)
    if not RunFolder(out).winner_json.is_file() or not RunFolder(out).run.is_file():
        raise EvolveError(f"{out} is not a finished run (no winner.json / run.json)")
    spec, maze = _read_run(out)
    w = load_winner(out)
    if "mazes" not in w:
        opts = episode_options(with_perturb_seed(spec.options, w["perturb_seeds"][0]), maze)
        res = evaluate_nets(maze, spec.algo, [w["net"]], w["phases"], options=opts)
        return _checked(out, w, {"generation": w["generation"], **res.summary(0)})
    per_maze = []
    for m, ph, ps in zip(w["mazes"], w["phases"], w["perturb_seeds"], strict=True):
        net = load_winner(out)["net"]  # a fresh network for each episode
        opts = episode_options(with_perturb_seed(spec.options, ps), m)
        per_maze.append(evaluate_nets(m, spec.algo, [net], ph, options=opts))
    r = {
        "generation": w["generation"],
        **mean_result(per_maze).summary(0),
        "mazes": [m.name for m in w["mazes"]],
        "per_maze": [r.summary(0) for r in per_maze],
    }
    return _checked(out, w, r)


REPLAY_TOL = 1e-6
"""How far a replayed fitness may be from the stored one and still reproduce it (paper units)."""


def _checked(out: Path, w: dict[str, Any], r: dict[str, Any]) -> dict[str, Any]:
    """``r`` with the stored fitness and whether the replay reproduces it, and the version note."""
    stored = w["fitness"]
    ok = bool(abs(r["fitness"] - stored) <= REPLAY_TOL)
    return {**r, "stored_fitness": stored, "reproduces": ok, "version_note": version_note(out)}
