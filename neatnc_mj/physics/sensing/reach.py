"""Border cells whose reach scales with what the robot sees (``--cells spine:reach=auto``).

The paper's cells span a fixed R = 1 m (3 x 3 squares of 0.67 m): in a 1.3 m corridor both side
walls fill the side cells all the time, and in a 3.8 m hall nothing fills any. Here each agent's
cells span its own reach, ``REACH_FACTOR`` times its distance to the nearest wall's centre line,
rounded to ``REACH_STEP`` and clipped to ``REACH_RANGE``: the nearest wall lies half-way out, in the
middle of the ring of cells, whatever the maze's scale. Everything else is the ``spine`` model's
exact test (walls as centre lines, movers as points), at that reach (agents of one reach together:
a handful of compiled calls a step).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from neatnc_mj.physics.sensing.occupancy import Occupancy, box_distance

REACH_FACTOR = 2.0
"""Reach per metre to the nearest wall."""
REACH_STEP = 0.25
"""The reaches an agent can have are multiples of this (m)."""
REACH_RANGE = (0.5, 2.0)
"""The shortest and longest reach (m)."""


def auto_reach(distance: np.ndarray) -> np.ndarray:
    """The reach (m) of agents ``distance`` (m) from their nearest wall."""
    r = np.round(REACH_FACTOR * np.asarray(distance, dtype=np.float64) / REACH_STEP) * REACH_STEP
    return np.clip(r, *REACH_RANGE)


def auto_border(model: Any, poses: np.ndarray, movers: np.ndarray) -> np.ndarray:
    """(n, 9) border grids of ``poses`` with ``movers`` ((M, 2) or (n, M, 2) points) for a
    ``Geometry`` model with ``reach=auto`` (spines of walls and movers)."""
    occ: Occupancy = model._occ
    poses = np.asarray(poses, dtype=np.float64)
    near = (
        box_distance(poses[:, :2], occ.boxes).min(1)
        if len(occ.boxes)
        else np.full(len(poses), np.inf)
    )
    reach = auto_reach(near)
    cache = model.__dict__.setdefault("_reach_occ", {})
    out = np.zeros((len(poses), 9))
    for r in np.unique(reach):
        g = np.flatnonzero(reach == r)
        if float(r) not in cache:
            cache[float(r)] = Occupancy(occ.boxes, float(r))
        pts = movers[g] if movers.ndim == 3 else movers
        o = cache[float(r)]
        if model.mover_value != 1.0:
            out[g] = o.points_border_apart(poses[g], pts, model.mover_value)
        else:
            out[g] = o.points_border(poses[g], pts)
    return out
