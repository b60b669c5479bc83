"""Where the flat modules of releases before the floors went: a pickle written then names
``neatnc_mj.evolve.RunSpec``; ``Unpickler`` finds it at its new home. Nothing else is loosened:
a class that is in none of the new modules is looked up as pickle would."""

from __future__ import annotations

import importlib
import pickle
from typing import Any

MOVED: dict[str, tuple[str, ...]] = {
    "neatnc_mj.errors": ("neatnc_mj.core.errors",),
    "neatnc_mj.io": ("neatnc_mj.core.io",),
    "neatnc_mj.raysetup": ("neatnc_mj.core.raysetup",),
    "neatnc_mj.tb": ("neatnc_mj.core.tb",),
    "neatnc_mj.maze": ("neatnc_mj.world.maze",),
    "neatnc_mj.mazegen": ("neatnc_mj.world.mazegen",),
    "neatnc_mj.mazeimport": ("neatnc_mj.world.mazeimport",),
    "neatnc_mj.world": ("neatnc_mj.world.mjcf",),
    "neatnc_mj.robot": ("neatnc_mj.world.robot",),
    "neatnc_mj.geodesic": ("neatnc_mj.world.geodesic",),
    "neatnc_mj.sim": ("neatnc_mj.physics.simulator",),
    "neatnc_mj.kernels": ("neatnc_mj.physics.kernels",),
    "neatnc_mj.perturb": ("neatnc_mj.physics.perturb",),
    "neatnc_mj.cells": ("neatnc_mj.physics.sensing.cells",),
    "neatnc_mj.border": ("neatnc_mj.physics.sensing.border",),
    "neatnc_mj.occupancy": ("neatnc_mj.physics.sensing.occupancy",),
    "neatnc_mj.sensors": ("neatnc_mj.physics.sensing.rays",),
    "neatnc_mj.fitness": ("neatnc_mj.task.fitness",),
    "neatnc_mj.episode": ("neatnc_mj.task.episode",),
    "neatnc_mj.popnet": ("neatnc_mj.task.popnet",),
    "neatnc_mj.novelty": ("neatnc_mj.algos.neat.novelty", "neatnc_mj.task.arena"),
    "neatnc_mj.render": ("neatnc_mj.viz.render",),
    "neatnc_mj.renderproc": ("neatnc_mj.viz.renderproc",),
    "neatnc_mj.panel": ("neatnc_mj.viz.panel",),
    "neatnc_mj.mazeplot": ("neatnc_mj.viz.mazeplot",),
    "neatnc_mj.plots": ("neatnc_mj.viz.plots",),
    "neatnc_mj.runfolder": ("neatnc_mj.runs.folder",),
    "neatnc_mj.runjson": ("neatnc_mj.runs.runjson",),
    "neatnc_mj.algorithms": ("neatnc_mj.algos.registry",),
    "neatnc_mj.evolve": (
        "neatnc_mj.algos.neat.evolve",
        "neatnc_mj.algos.neat.spec",
        "neatnc_mj.algos.neat.config",
        "neatnc_mj.algos.neat.evaluator",
        "neatnc_mj.algos.neat.state",
        "neatnc_mj.algos.neat.replay",
        "neatnc_mj.runs.provenance",
    ),
    "neatnc_mj.netjson": ("neatnc_mj.algos.neat.netjson",),
    "neatnc_mj.handoff": ("neatnc_mj.algos.neat.handoff",),
    "neatnc_mj.ppo": ("neatnc_mj.algos.ppo.train",),
    "neatnc_mj.classical": ("neatnc_mj.algos.classical.controllers",),
    "neatnc_mj.baseline": ("neatnc_mj.algos.classical.baseline",),
    "neatnc_mj.evaluate": ("neatnc_mj.studies.evaluate",),
    "neatnc_mj.experiment": ("neatnc_mj.studies.experiment",),
    "neatnc_mj.robustness": ("neatnc_mj.studies.robustness",),
    "neatnc_mj.report": ("neatnc_mj.studies.report",),
    "neatnc_mj.stats": ("neatnc_mj.studies.stats",),
    "neatnc_mj.traces": ("neatnc_mj.studies.traces",),
    "neatnc_mj.dynamics": ("neatnc_mj.studies.dynamics",),
    "neatnc_mj.viewer": ("neatnc_mj.studies.viewer",),
    "neatnc_mj.cli": ("neatnc_mj.cli.main",),
    "neatnc_mj.cli_args": ("neatnc_mj.cli.args",),
    "neatnc_mj.cli_evaluate": ("neatnc_mj.cli.evaluate",),
    "neatnc_mj.cli_evolve": ("neatnc_mj.cli.evolve",),
    "neatnc_mj.cli_experiment": ("neatnc_mj.cli.experiment",),
    "neatnc_mj.cli_maze": ("neatnc_mj.cli.maze",),
    "neatnc_mj.cli_ppo": ("neatnc_mj.cli.ppo",),
    "neatnc_mj.cli_render": ("neatnc_mj.cli.render", "neatnc_mj.studies.renderrun"),
    "neatnc_mj.cli_robustness": ("neatnc_mj.cli.robustness",),
    "neatnc_mj.cli_view": ("neatnc_mj.cli.view",),
}
"""Old module -> the modules its names live in now (a split module has several)."""


def new_home(module: str, name: str) -> str:
    """The module that holds ``module.name`` today (``module`` itself if it did not move)."""
    homes = [
        new
        for new in MOVED.get(module, ())
        if hasattr(importlib.import_module(new), name.split(".")[0])
    ]
    defining = [
        new
        for new in homes
        if getattr(getattr(importlib.import_module(new), name.split(".")[0]), "__module__", None)
        == new
    ]
    return (defining or homes or [module])[0]


class Unpickler(pickle.Unpickler):
    """A pickle reader that maps the old module paths of this package to the new ones."""

    def find_class(self, module: str, name: str) -> Any:
        return super().find_class(new_home(module, name), name)


def loads(data: bytes) -> Any:
    """``pickle.loads`` through ``Unpickler``."""
    import io

    return Unpickler(io.BytesIO(data)).load()
