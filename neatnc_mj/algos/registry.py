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
    """``cells``, ``radar`` or ``cells_radar`` (``episode.OBSERVATIONS``); PPO's comes from its
    run."""
    summary: str
    config: str | None = None
    """The shipped neat-python INI (``neat`` family)."""
    n_inputs: int | None = None
    """Inputs of the evolved networks (``neat`` family)."""
    controller: str | None = None
    """The ``neatnc_mj.algos.classical.controllers`` class that drives the robot (``classical``
    family)."""

    @property
    def trains(self) -> bool:
        return self.family != "classical"

    def make_controller(self) -> Any:
        """A fresh controller for one episode (``classical`` family)."""
        if self.controller is None:
            raise AlgorithmError(f"{self.name} is trained, not written: load its run instead")
        from neatnc_mj.algos.classical import controllers as classical

        factory: Callable[[], Any] = getattr(classical, self.controller).fresh
        return factory()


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
            "neat-nc-radar", "NEAT-NC + radar", "neat", "cells_radar",
            "NEAT-NC on the navigation cells and the radar's 8 ranges (recurrent, 29 inputs)",
            config="neat-nc-radar.ini", n_inputs=29,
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
