"""What a family of algorithms does for the rest of the package: one ``Driver`` per family.

Everything that handles "a run of some algorithm" (``evaluate``, ``benchmark``, ``render``,
``view``, ``report``, the sweeps) asks the algorithm's driver (``algos.get(name).driver``) and
never branches on a family's name, as dm_control's ``suite.load`` hands out environments. A new
family is a ``Driver`` subclass and a registry entry; nothing else changes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import numpy as np

    from neatnc_mj.runs.folder import RunInfo
    from neatnc_mj.task.episode import Trace
    from neatnc_mj.world.maze import Maze


FITNESS_TOL = 1e-6
"""How far a re-simulated fitness may be from the stored one (paper units)."""


@dataclass
class Replayed:
    """A run's scored episode played again: its trace and the fitness to check it against."""

    trace: Trace
    got: float
    want: float
    what: str
    """What was re-simulated, for the mismatch message (``the re-simulated winner``)."""
    rtol: float = 0.0


class Player:
    """A loaded run's controller, ready to play episodes in any maze."""

    def play(
        self, maze: Maze, seed: int, options: dict[str, Any], record: bool
    ) -> tuple[dict[str, Any], list]:
        """One episode in ``maze`` with the movers (and perturbations) of ``seed``, under the
        simulator ``options`` (sensing, motion, perturbation); its summary and, with
        ``record``, the poses."""
        raise NotImplementedError


class Driver:
    """The behaviour of one family of algorithms. Subclasses override what their family does."""

    family = ""
    how = ""
    """How a run of the family is made, for error messages (``neatnc evolve``)."""
    trains = True
    """Whether the family needs training (a classical controller does not)."""
    has_population = False
    """Whether a run holds a final population whose paths can be drawn."""

    def load(self, folder: Path, spec: dict[str, Any]) -> RunInfo:
        """A finished run folder of the family, read and checked (nothing unpickled)."""
        raise NotImplementedError

    def player(self, info: RunInfo) -> Player:
        """The run's controller, to play held-out episodes."""
        raise NotImplementedError

    def replay(self, info: RunInfo) -> Replayed:
        """The run's scored episode, re-simulated."""
        raise NotImplementedError

    def population_traces(self, info: RunInfo, trust: bool) -> list[Trace]:
        """The final population's traces (none for a family without a population)."""
        return []

    def policy(self, info: RunInfo) -> Callable[[np.ndarray], np.ndarray]:
        """obs -> (angular, linear) for a live viewer; a fresh one starts a fresh episode."""
        raise NotImplementedError

    def budget(self, algo: Any, budget: Any) -> dict[str, Any]:
        """The fields of a sweep's budget that a run of ``algo`` uses, as its ``run.json``
        stores them."""
        raise NotImplementedError

    def resumable(self, folder: Path) -> bool:
        """Whether ``folder`` holds a started run of the family that can be resumed."""
        return False

    def start(
        self, algo: str, maze: str, seed: int, budget: Any, folder: Path, tensorboard: str | None
    ) -> dict[str, Any]:
        """Run ``algo`` from scratch into ``folder`` with a sweep's ``budget``; its result."""
        raise NotImplementedError

    def resume(self, folder: Path, tensorboard: str | None, trust: bool) -> dict[str, Any]:
        """Continue the run in ``folder``; its result."""
        raise NotImplementedError

    def convergence(self, folder: Path) -> tuple[str, Any] | None:
        """How a run's learning went, for the report's curves: ``("generations", stats)`` or
        ``("episodes", checkpoint)``, or None when the folder has no record of it."""
        return None


def perturbed(budget: Any) -> dict[str, Any]:
    """A budget's perturbation field, where it has one (so older folders match)."""
    return {"perturb": budget.perturb} if budget.perturb else {}


def sensing_budget(algo: Any, budget: Any) -> dict[str, Any]:
    """The sensing and motion fields of a budget that a run of ``algo`` uses (motion recorded
    only where it differs from physics, so older folders match)."""
    out: dict[str, Any] = {}
    if "cells" not in algo.observation:  # the radar's (radar, radar+pose): its range
        out["radar_range"] = budget.radar_range
    else:
        out["cells"] = budget.cells
    if budget.motion != "physics":
        out["motion"] = budget.motion
    return out
