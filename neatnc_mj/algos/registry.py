"""The algorithm registry: every algorithm the project knows, in one place that every caller asks.

An entry says what the algorithm is called in reports, what its controller reads, and how it
comes to drive a robot: ``neat`` entries are evolved by ``neatnc_mj.algos.neat.evolve`` from
their shipped neat-python INI, ``ppo`` is trained by ``neatnc_mj.algos.ppo.train``, and
``classical`` entries are written controllers (``neatnc_mj.algos.classical.controllers``) that
need no training. The command line (``evolve``,
``experiment``, ``evaluate``, ``report``, ``render``, ``view``) and the sweeps take their names and
choices from here, so adding an algorithm is one entry (and, for a new family, its driver).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from neatnc_mj.core.errors import NeatncError

FAMILIES = ("neat", "ppo", "classical")


class AlgorithmError(NeatncError, ValueError):
    """An unknown algorithm name, or one of the wrong family for the command."""


@dataclass(frozen=True)
class Algorithm:
    """One algorithm: its name, report label, family and what its controller reads."""

    name: str
    label: str
    family: str
    """``neat`` (evolved networks), ``ppo`` (a trained policy) or ``classical`` (no training)."""
    observation: str
    """``cells``, ``radar`` or ``radar+pose`` (``episode.OBSERVATIONS``); PPO's comes from its
    run."""
    summary: str
    config: str | None = None
    """The shipped neat-python INI (``neat`` family)."""
    n_inputs: int | None = None
    """Inputs of the evolved networks (``neat`` family)."""
    controller: str | None = None
    """The class that drives the robot (``classical`` family): a name in
    ``neatnc_mj.algos.classical.controllers``, or ``module.Class`` of another module there."""
    uses_map: bool = False
    """Whether the controller is handed the maze (a navigation stack's known map); the mapless
    ones are not."""

    @property
    def trains(self) -> bool:
        return self.family != "classical"

    def make_controller(self, maze: Any = None) -> Any:
        """A fresh controller for one episode (``classical`` family); one that ``uses_map`` is
        handed ``maze``."""
        if self.controller is None:
            raise AlgorithmError(f"{self.name} is trained, not written: load its run instead")
        import importlib

        module, _, cls = self.controller.rpartition(".")
        classical = importlib.import_module(f"neatnc_mj.algos.classical.{module or 'controllers'}")
        factory: Callable[..., Any] = getattr(classical, cls).fresh
        if not self.uses_map:
            return factory()
        if maze is None:
            raise AlgorithmError(f"{self.name} drives on the known maze: it needs the maze")
        return factory(maze)


REGISTRY: dict[str, Algorithm] = {
    a.name: a
    for a in (
        Algorithm(
            "neat-nc", "NEAT-NC", "neat", "cells", "NEAT on the navigation cells (recurrent)",
            config="neat-nc.ini", n_inputs=21,
        ),
        Algorithm(
            "neat", "NEAT", "neat", "radar", "NEAT on the radar (feed-forward)",
            config="neat.ini", n_inputs=8,
        ),
        Algorithm("ppo", "PPO", "ppo", "radar", "PPO (Stable-Baselines3) on the radar or cells"),
        Algorithm(
            "wall-follower", "wall follower", "classical", "cells",
            "right-hand wall following on the border cells, at the goal once it is in view",
            controller="WallFollower",
        ),
        Algorithm(
            "bug2", "Bug2", "classical", "cells",
            "at the goal's bearing, round walls by the right hand, leaving them by the Pledge rule",
            controller="Bug2",
        ),
        Algorithm(
            "wall-follower-radar", "radar wall follower", "classical", "radar+pose",
            "right-hand wall following at a distance on the 8 ranges, a mover guard, at the goal "
            "once it is within 1 m and clear",
            controller="radar.RadarWallFollower",
        ),
        Algorithm(
            "wall-follower-radar-left", "radar wall follower (left)", "classical", "radar+pose",
            "the radar wall follower by the left hand",
            controller="radar.RadarWallFollowerLeft",
        ),
        Algorithm(
            "bug2-radar", "radar Bug2", "classical", "radar+pose",
            "Bug2 on the pose and goal (the M-line), obstacles rounded by the radar wall follower "
            "(right hand)",
            controller="radar.RadarBug2",
        ),
        Algorithm(
            "bug2-radar-left", "radar Bug2 (left)", "classical", "radar+pose",
            "radar Bug2 rounding obstacles by the left hand",
            controller="radar.RadarBug2Left",
        ),
        Algorithm(
            "dwa", "route + DWA", "classical", "radar+pose",
            "a global route on the known maze (geodesic field) and a Dynamic Window Approach on "
            "the radar: the navigation-stack reference, with a map",
            controller="dwa.DWA", uses_map=True,
        ),
    )
}  # fmt: skip


def names(family: str | None = None) -> tuple[str, ...]:
    """The registered names, in report order, of one family or all."""
    return tuple(n for n, a in REGISTRY.items() if family is None or a.family == family)


def get(name: str, families: tuple[str, ...] = FAMILIES, what: str = "algorithm") -> Algorithm:
    """The entry of ``name``; a one-line ``AlgorithmError`` naming the choices if it is unknown
    or not of ``families``."""
    algo = REGISTRY.get(name)
    if algo is not None and algo.family in families:
        return algo
    choices = ", ".join(n for n, a in REGISTRY.items() if a.family in families)
    if algo is None:
        raise AlgorithmError(f"unknown {what} {name!r}: choose one of {choices}")
    how = {"neat": "neatnc evolve", "ppo": "neatnc train-ppo", "classical": "no training"}
    raise AlgorithmError(
        f"{name!r} does not work here ({how[algo.family]} is its way): choose one of {choices}"
    )


def label(name: str) -> str:
    """The report label of ``name`` (the name itself if it is not registered)."""
    a = REGISTRY.get(name)
    return a.label if a is not None else name
