"""Novelty search (Lehman and Stanley 2011): genomes bred for behaving unlike the others.

With ``neatnc evolve --novelty``, a genome's selection score is its novelty: the mean distance
from its behaviour to its ``K_NEAREST`` nearest neighbours among the generation's other
behaviours and an archive of past ones; the fitness (the paper's or the geodesic) is still
measured, recorded and picks the winner. A behaviour is, in each of the generation's mazes,
where the robot ended (x, y in m) and which 1 m x 1 m cells of the arena it passed (one number
per cell, 1 m if it passed it), so two robots that end at the same spot by different ways are
still told apart. Each generation the ``ARCHIVE_PER_GENERATION`` most novel behaviours join the
archive (deterministic, so a run is reproducible and resumes exactly).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from neatnc_mj.task.arena import CELL

K_NEAREST = 15
"""Neighbours a behaviour's novelty averages over (Lehman and Stanley's maze runs: 15)."""
ARCHIVE_PER_GENERATION = 2
"""Behaviours added to the archive each generation: the most novel of the generation."""


def behaviour(ends: Sequence[np.ndarray], passed: Sequence[np.ndarray]) -> np.ndarray:
    """(n, d) behaviours from each maze's end positions (n, 2) and passed cells (n, cells)."""
    parts = []
    for end, cells in zip(ends, passed, strict=True):
        parts += [np.asarray(end, dtype=np.float64), np.asarray(cells, dtype=np.float64) * CELL]
    return np.concatenate(parts, axis=1)


def novelty(behaviours: np.ndarray, archive: np.ndarray, k: int = K_NEAREST) -> np.ndarray:
    """(n,) mean Euclidean distance of each behaviour to its ``k`` nearest among the others of
    the generation and the archive (m, d); fewer neighbours where there are fewer."""
    b = np.asarray(behaviours, dtype=np.float64)
    ref = np.concatenate([b, archive]) if len(archive) else b
    d = np.sqrt(((b[:, None, :] - ref[None, :, :]) ** 2).sum(-1))
    d[np.arange(len(b)), np.arange(len(b))] = np.inf  # not its own neighbour
    m = min(k, ref.shape[0] - 1)
    if m < 1:
        return np.zeros(len(b))
    return np.sort(d, axis=1)[:, :m].mean(1)


def grow_archive(archive: np.ndarray, behaviours: np.ndarray, scores: np.ndarray) -> np.ndarray:
    """The archive with the generation's ``ARCHIVE_PER_GENERATION`` most novel behaviours
    (ties: the first)."""
    top = np.argsort(-np.asarray(scores), kind="stable")[:ARCHIVE_PER_GENERATION]
    add = np.asarray(behaviours, dtype=np.float64)[top]
    return np.concatenate([archive, add]) if len(archive) else add
