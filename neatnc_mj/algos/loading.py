"""A run folder read by the driver of the algorithm that made it, or a classical controller
asked for by name: what ``evaluate``, ``render``, ``view`` and ``benchmark`` start from."""

from __future__ import annotations

from pathlib import Path

import neatnc_mj.algos.registry as registry
from neatnc_mj.runs.folder import RunFolderError, RunInfo, read_spec


def load_run(run: str | Path) -> RunInfo:
    """Read a finished run (run.json, maze.json and the winner of its algorithm), or raise a
    one-line ``RunFolderError``. Nothing of a run folder is unpickled here."""
    p = Path(run)
    algo, spec = read_spec(p)
    if algo is None or algo not in registry.REGISTRY:
        raise RunFolderError(
            f"{p}: runs of algorithm {algo!r} cannot be read (known: "
            f"{', '.join(registry.names())}); a backend that yields a Trace can use "
            "neatnc_mj.viz.render"
        )
    return registry.get(algo).driver.load(p, spec)


def controller_info(algo: str, cells: str | None = None) -> RunInfo:
    """An algorithm that needs no training, asked for by name, as a run without a folder."""
    from neatnc_mj.physics.sensing.border import DEFAULT_CELLS, check_sensing
    from neatnc_mj.world.robot import RADAR_RANGE

    a = registry.get(algo, registry.families(trains=False), "classical controller")
    cells = check_sensing(cells or DEFAULT_CELLS, RADAR_RANGE)  # a SensingError names the part
    spec = {"algo": a.name, "cells": cells, "radar_range": RADAR_RANGE}
    return RunInfo(None, spec, None, {})
