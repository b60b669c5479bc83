"""The episodes a finished run scored, re-simulated: the winner's trace (checked against its stored
fitness), the final population's traces, and a multi-maze winner's trace in each of its mazes.

Traces are the interface of everything that shows a run (``render``, ``view``, ``evaluate``'s
maps): whatever drives the robot (an evolved network, a PPO policy, a classical controller), a
``Trace`` is what is drawn. A re-simulation that does not give the stored fitness raises a
one-line ``TraceMismatch`` (or, with ``strict=False``, warns): a video must show the episode that
was scored.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from neatnc_mj.algos import registry as algorithms
from neatnc_mj.algos.driver import FITNESS_TOL
from neatnc_mj.algos.ppo.driver import POLICY_RTOL  # noqa: F401 (its one public name)
from neatnc_mj.core.errors import NeatncError
from neatnc_mj.runs.folder import RunInfo
from neatnc_mj.task.episode import with_perturb_seed
from neatnc_mj.task.spec import TaskSpec

if TYPE_CHECKING:
    from neatnc_mj.task.episode import Trace


class TraceMismatch(NeatncError, ValueError):
    """A re-simulated episode that does not give the fitness the run stored."""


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

    w = info.winner
    if "mazes" in w:  # a multi-maze run: its episode in the first of its mazes
        return multi_traces(info, strict)[0]
    r = algorithms.get(info.spec["algo"]).driver.replay(info)
    _checked(info, r.got, r.want, r.what, strict, r.rtol)
    return r.trace


def population_traces(info: RunInfo, trust: bool = False) -> list[Trace]:
    """Traces of the final generation's population, re-simulated with that generation's movers
    (none for a run with one policy, such as PPO's). The population is in the run's
    checkpoint, a pickle, read only if this user's key signed it (or with ``trust``); otherwise,
    or where there is none (an exported folder), the winner is drawn alone, with a warning."""
    return algorithms.get(info.spec["algo"]).driver.population_traces(info, trust)


def multi_traces(info: RunInfo, strict: bool = True) -> list[Trace]:
    """The winner of a multi-maze run in each of its mazes (with its movers there); the mean
    fitness is checked against the stored one."""
    import copy

    from neatnc_mj.algos.neat.evaluator import evaluate_nets

    w, traces, fits = info.winner, [], []
    base = copy.deepcopy(w["net"])  # each episode starts from the network's fresh state
    seeds = w.get("perturb_seeds") or [None] * len(w["mazes"])
    for maze, ph, ps in zip(w["mazes"], w["phases"], seeds, strict=True):
        opts = with_perturb_seed(TaskSpec.of(info.spec).options, ps)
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
