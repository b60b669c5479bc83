"""The arena's 1 m cells: which cells a robot passed (novelty search's behaviour, the episode's
record of where each agent went)."""

from __future__ import annotations

import math

import numpy as np

CELL = 1.0
"""Side (m) of the arena cells a behaviour records as passed."""


def grid_shape(size: tuple[float, float]) -> tuple[int, int]:
    """(columns, rows) of ``CELL`` cells covering an arena of ``size`` (m)."""
    return max(1, math.ceil(size[0] / CELL)), max(1, math.ceil(size[1] / CELL))


def cell_index(xy: np.ndarray, size: tuple[float, float]) -> np.ndarray:
    """(n,) the arena cell of each position (n, 2), clipped to the arena."""
    cols, rows = grid_shape(size)
    c = np.clip(np.floor(xy[:, 0] / CELL), 0, cols - 1).astype(np.intp)
    r = np.clip(np.floor(xy[:, 1] / CELL), 0, rows - 1).astype(np.intp)
    return r * cols + c
