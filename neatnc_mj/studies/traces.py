"""The episodes a finished run scored, re-simulated: the winner's trace (checked against its stored
fitness), the final population's traces, and a multi-maze winner's trace in each of its mazes.

Traces are the interface of everything that shows a run (``render``, ``view``, ``evaluate``'s
maps): whatever drives the robot (an evolved network, a PPO policy, a classical controller), a
``Trace`` is what is drawn. A re-simulation that does not give the stored fitness raises a
one-line ``TraceMismatch`` (or, with ``strict=False``, warns): a video must show the episode that
was scored.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from neatnc_mj.algos import registry as algorithms
from neatnc_mj.core.errors import NeatncError
from neatnc_mj.runs.folder import RunFolderError, RunInfo
from neatnc_mj.task.episode import with_perturb_seed

if TYPE_CHECKING:
    from neatnc_mj.task.episode import Trace


class TraceMismatch(NeatncError, ValueError):
    """A re-simulated episode that does not give the fitness the run stored."""


FITNESS_TOL = 1e-6
"""How far a re-simulated fitness may be from the stored one (paper units)."""
POLICY_RTOL = 1e-7
"""The same for a PPO policy, relative: its float32 network goes through torch's CPU kernels,
which round in other ways on other CPUs (1e-8 relative seen between two x86-64 machines)."""


def _sensing(spec: dict[str, Any]) -> dict[str, Any]:
    """The sensing options a run was made with (``cells``, ``radar_range``), and its
    ``fitness`` where it is not the paper's."""
    out = {"cells": spec["cells"], "radar_range": float(spec["radar_range"])}
    out |= {"perturb": spec["perturb"]} if spec.get("perturb") else {}
    return out | ({"fitness": spec["fitness"]} if spec.get("fitness", "paper") != "paper" else {})


def _options(spec: dict[str, Any]) -> dict[str, Any]:
    """The simulator options an evolution run was made with (its sensing and ``motion``)."""
    return {**_sensing(spec), "motion": spec.get("motion", "physics")}


def _mismatch(message: str, strict: bool, run: Path | None = None) -> None:
    if run is not None:
        from neatnc_mj.runs.provenance import version_note

        message += version_note(run)
    if strict:
        raise TraceMismatch(message)
    warnings.warn(message + " (drawn anyway)", stacklevel=3)


def _checked(info: RunInfo, got: float, want: float, what: str, strict: bool, rtol=0.0) -> None:
    """A re-simulated fitness ``got`` against the stored ``want``: a mismatch raises (or warns)."""
    if not abs(got - want) <= max(FITNESS_TOL, rtol * abs(want)):
        _mismatch(
            f"{info.path}: {what} now scores {got!r}, the run stored {want!r}; the code or the "
            "run's files changed, so a video would not show the scored episode",
            strict,
            info.path,
        )


def winner_trace(info: RunInfo, strict: bool = True) -> Trace:
    """Re-simulate a run's winner with its movers; its trace, checked against its fitness (a
    mismatch raises, or with ``strict=False`` warns: another CPU can round one run otherwise)."""
    from neatnc_mj.task.episode import Trace

    algo, w = info.spec["algo"], info.winner
    family = algorithms.get(algo).family
    if "mazes" in w:  # a multi-maze run: its episode in the first of its mazes
        return multi_traces(info, strict)[0]
    if family == "classical":
        from neatnc_mj.algos.classical.baseline import drive

        res = drive(algo, info.maze, int(info.spec["seed"]), record=True, **_options(info.spec))
        _checked(info, float(res.fitness[0]), float(w["fitness"]), "the controller", strict)
        return res.traces[0]
    if family == "ppo":
        from neatnc_mj.algos.ppo.train import load_model, run_policy

        trace = Trace()
        model = load_model(info.path)
        sensing = _sensing(info.spec)
        spec = info.spec
        ep = run_policy(model, info.maze, spec["observation"], spec["seed"], trace, sensing=sensing)
        what = "the deterministic policy"
        _checked(info, float(ep["fitness"]), float(w["fitness"]), what, strict, POLICY_RTOL)
        return trace
    from neatnc_mj.algos.neat.evaluator import evaluate_nets

    opts = with_perturb_seed(_options(info.spec), w.get("perturb_seeds", [None])[0])
    res = evaluate_nets(info.maze, algo, [w["net"]], w["phases"], record=[0], options=opts)
    _checked(info, float(res.fitness[0]), float(w["fitness"]), "the re-simulated winner", strict)
    return res.traces[0]


def population_traces(info: RunInfo, trust: bool = False) -> list[Trace]:
    """Traces of the final generation's population, re-simulated with that generation's movers
    (none for a PPO run, which has one policy). The population is in ``checkpoint.pkl``, a
    pickle, read only if this user's key signed it (or with ``trust``); otherwise, or where
    there is none (an exported folder), the winner is drawn alone, with a warning."""
    from neatnc_mj.algos.neat.evaluator import evaluate_genomes
    from neatnc_mj.core.io import UntrustedFile, read_signed_pickle

    algo = info.spec["algo"]
    if algorithms.get(algo).family != "neat":  # one policy, no population
        return []
    ck, st = info.path / "checkpoint.pkl", info.path / "stats.json"
    if not ck.is_file() or not st.is_file():
        warnings.warn(
            f"{info.path} has no checkpoint.pkl (an exported run?): the final generation's "
            "paths are not drawn, only the winner's",
            stacklevel=2,
        )
        return []
    try:
        ckpt = read_signed_pickle(ck, trust)
    except UntrustedFile as e:
        warnings.warn(f"{e}; only the winner's path is drawn", stacklevel=2)
        return []
    except Exception as e:  # noqa: BLE001 (unpickling raises anything at all)
        raise RunFolderError(f"{ck} is unreadable (truncated or corrupt: {e})") from None
    try:
        stats = json.loads(st.read_text())
        genomes = list(ckpt["population"].population.values())
        last = stats[-1]
        if "phases" in last:
            phases = np.asarray(last["phases"], dtype=np.float64)
        else:  # a run from before the phases were recorded: draw them again from the seed
            from neatnc_mj.algos.neat.state import generation_phases

            phases = generation_phases(
                int(info.spec["seed"]), len(info.maze.movers), int(last["generation"])
            )
    except (OSError, ValueError, KeyError, IndexError, AttributeError, TypeError) as e:
        raise RunFolderError(f"{info.path}: cannot read the final population: {e}") from None
    if not genomes:
        return []
    n = len(genomes)
    res = evaluate_genomes(
        info.maze,
        algo,
        str(info.path / "config.ini"),
        genomes,
        phases,
        record=range(n),
        options=with_perturb_seed(_options(info.spec), (last.get("perturb_seeds") or [None])[0]),
    )
    for i, g in enumerate(genomes):
        stored = getattr(g, "fitness", None)
        if stored is not None and not abs(float(res.fitness[i]) - stored) <= FITNESS_TOL:
            raise RunFolderError(
                f"{info.path}: genome {g.key} of the final population re-simulates to "
                f"{float(res.fitness[i])!r}, the run stored {stored!r}"
            )
    return [res.traces[i] for i in range(n)]


def multi_traces(info: RunInfo, strict: bool = True) -> list[Trace]:
    """The winner of a multi-maze run in each of its mazes (with its movers there); the mean
    fitness is checked against the stored one."""
    import copy

    from neatnc_mj.algos.neat.evaluator import evaluate_nets

    w, traces, fits = info.winner, [], []
    base = copy.deepcopy(w["net"])  # each episode starts from the network's fresh state
    seeds = w.get("perturb_seeds") or [None] * len(w["mazes"])
    for maze, ph, ps in zip(w["mazes"], w["phases"], seeds, strict=True):
        opts = with_perturb_seed(_options(info.spec), ps)
        res = evaluate_nets(maze, info.spec["algo"], [copy.deepcopy(base)], ph, [0], opts)
        traces.append(res.traces[0])
        fits.append(float(res.fitness[0]))
    got, want = float(np.mean(fits)), float(w["fitness"])
    if not abs(got - want) <= FITNESS_TOL:
        _mismatch(
            f"{info.path}: the re-simulated winner scores {got!r} (mean of its mazes), the run "
            f"stored {want!r}",
            strict,
            info.path,
        )
    return traces
