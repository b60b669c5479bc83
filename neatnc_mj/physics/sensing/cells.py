"""Navigation-cell encoding of the NEAT-NC paper (Algorithm 1), exact and vectorised.

Frames and units
----------------
World frame: right-handed, metres, headings in radians, counter-clockwise positive.
Agent frame: origin at the agent, x ahead of the agent, y to its left. A world point P is
taken into the agent frame by ``d = P - (x, y)`` followed by a rotation by ``-theta``::

    r_x = dx cos(-theta) - dy sin(-theta)
    r_y = dx sin(-theta) + dy cos(-theta)

Grids
-----
The square ``[-R, R] x [-R, R]`` around the agent (``R = radius``) is split into 3 x 3 cells
of side ``D = 2R/3``; a point in range falls into::

    col = floor((r_x + R) / D)      row = floor((r_y + R) / D)

and that cell is set to 1.0. Cells are flattened row-major, ``index = row * 3 + col``::

                   col 0 (behind)  col 1   col 2 (ahead)
     row 2 (left)        6           7        8
     row 1               3           4        5
     row 0 (right)       0           1        2

Obstacle points go to the *border* grid, the goal to the *place* grid.

Output vector (``N_CELLS = 21`` float64 values)
-----------------------------------------------
===========  =======  ================================================
slice        size     content
===========  =======  ================================================
``BORDER``   9        border grid (obstacle points), row-major
``PLACE``    9        place grid (the goal), row-major
``HEAD``     2        ``sin a, cos a`` with
                      ``a = atan2(goal_y - y, goal_x - x) - theta``
``SPEED``    1        ``clip(v / v_max, 0, 1)``
===========  =======  ================================================

Decisions (where the paper is silent or its code differs)
---------------------------------------------------------
* **Range is inclusive.** A point counts when ``dx**2 + dy**2 <= R**2`` (world offsets,
  so the test is exact for axis-aligned offsets); the goal likewise.
* **Indices are clamped to [0, 2].** A point at distance exactly R dead ahead gives
  ``col = 3`` by the formula (``(R + R) / D = 3``); it is clamped to col 2, so every point
  within R lands in a cell. The paper's code drops out-of-range indices instead; the two
  differ only for points at exactly R on the +x or +y axis of the agent frame (and for
  points within rounding error of R on the -x / -y axis, which clamping keeps in col/row 0).
* **Inner boundaries go to the higher-index cell** (floor semantics): ``r_x = -R/3`` gives
  col 1, ``r_x = +R/3`` gives col 2; rows alike.
* **A point at the agent's own position** lands in the centre cell (row 1, col 1, index 4).
* **Multiple points in one cell** still give 1.0 (occupancy, not a count).
* **Missing points.** Any point row containing NaN is ignored; this is how a batch marks
  "no hit" for a ray. The number of points K may be 0.
* **Goal outside R** leaves the place grid all zero; the head direction is still set.
* **Goal exactly at the agent's position**: ``atan2(0, 0) = 0``, so ``a = -theta`` and the
  head cells are ``(sin(-theta), cos(-theta))``; the place grid gets the centre cell.
* **Speed** is ``v / v_max`` clipped to [0, 1]; a negative speed gives 0.
* **Validation.** Wrong shapes, non-finite poses / speeds / goal, and ``radius <= 0`` or
  ``v_max <= 0`` raise ``ValueError``. Only NaN marks a missing point (not inf).

``encode`` is ``encode_batch`` on a batch of one, so both give bit-identical results.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from neatnc_mj.physics import kernels

__all__ = ["BORDER", "HEAD", "N_CELLS", "PLACE", "SPEED", "encode", "encode_batch"]

N_CELLS: int = 21
"""Length of the encoded vector."""
BORDER: slice = slice(0, 9)
"""Border grid (obstacle points), row-major 3 x 3."""
PLACE: slice = slice(9, 18)
"""Place grid (goal), row-major 3 x 3."""
HEAD: slice = slice(18, 20)
"""Head direction: sin, cos of the goal bearing relative to the heading."""
SPEED: int = 20
"""Speed cell: v / v_max clipped to [0, 1]."""

# Points that do not count (NaN or out of range) are scattered into the first head cell,
# which is overwritten afterwards, so no scratch grid is needed.
_DUMP = 18

FloatArray = NDArray[np.float64]


def _check_positive(name: str, value: float) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number > 0, got {value!r}") from exc
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return value


def _as_float(name: str, value: Any) -> FloatArray:
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric array-like: {exc}") from exc


@lru_cache(maxsize=32)
def _scatter_offsets(n: int, k: int) -> tuple[FloatArray, FloatArray]:
    """Offsets into the flattened (n * 21,) output for the (n, k + 1) point/goal table.

    Returns ``base``: ``21 * agent`` for the k obstacle columns and ``21 * agent + 9`` for
    the goal column (k), and ``dump``: ``21 * agent + 18``. Both are float64 (n, k + 1),
    read-only and cached per (n, k).
    """
    agent = np.arange(n, dtype=np.float64)[:, None] * N_CELLS
    base = np.zeros((n, k + 1))
    base[:, k] = PLACE.start
    base += agent
    dump = np.empty((n, k + 1))
    dump[...] = agent + _DUMP
    base.flags.writeable = False
    dump.flags.writeable = False
    return base, dump


def encode_batch(
    poses: ArrayLike,
    speeds: ArrayLike,
    goal: ArrayLike,
    points: ArrayLike,
    *,
    radius: float = 1.0,
    v_max: float = 0.30,
    out: FloatArray | None = None,
) -> FloatArray:
    """Encode n agents at once.

    Args:
        poses: (n, 3) agent poses ``(x, y, heading)`` in the world frame.
        speeds: (n,) agent speeds in m/s.
        goal: (2,) goal position shared by all agents.
        points: (n, K, 2) obstacle points in world coordinates; rows with NaN are ignored.
            K may be 0.
        radius: sensing radius R in metres (> 0).
        v_max: speed that maps to 1.0 (> 0).
        out: optional preallocated float64 array of shape (n, 21) to write into.

    Returns:
        (n, 21) float64 array (``out`` if given); see the module docstring for the layout.

    Raises:
        ValueError: on a wrong shape, non-finite poses / speeds / goal, ``radius <= 0`` or
            ``v_max <= 0``.
    """
    radius = _check_positive("radius", radius)
    v_max = _check_positive("v_max", v_max)
    poses = _as_float("poses", poses)
    if poses.ndim != 2 or poses.shape[1] != 3:
        raise ValueError(f"poses must have shape (n, 3), got {poses.shape}")
    n = poses.shape[0]
    speeds = _as_float("speeds", speeds)
    if speeds.shape != (n,):
        raise ValueError(f"speeds must have shape (n,) = ({n},), got {speeds.shape}")
    goal = _as_float("goal", goal)
    if goal.shape != (2,):
        raise ValueError(f"goal must have shape (2,), got {goal.shape}")
    points = _as_float("points", points)
    if points.ndim != 3 or points.shape[0] != n or points.shape[2] != 2:
        raise ValueError(f"points must have shape (n, K, 2) = ({n}, K, 2), got {points.shape}")
    # One cheap reduction on the fast path; name the culprit only when it fails.
    if not math.isfinite(np.add.reduce(poses, axis=None) + np.add.reduce(speeds) + goal.sum()):
        for name, arr in (("poses", poses), ("speeds", speeds), ("goal", goal)):
            if not np.isfinite(arr).all():
                raise ValueError(f"{name} must be finite")
    if out is None:
        out = np.empty((n, N_CELLS))
    elif not isinstance(out, np.ndarray) or out.dtype != np.float64 or out.shape != (n, N_CELLS):
        got = (
            f"{out.dtype} array of shape {out.shape}"
            if isinstance(out, np.ndarray)
            else type(out).__name__
        )
        raise ValueError(f"out must be a float64 array of shape (n, 21) = ({n}, 21), got {got}")

    if out.flags.c_contiguous:
        _encode_into(out.reshape(-1), poses, speeds, goal, points, radius, v_max)
    else:
        flat = np.empty(n * N_CELLS)
        _encode_into(flat, poses, speeds, goal, points, radius, v_max)
        out[...] = flat.reshape(n, N_CELLS)
    return out


def encode_trusted(
    poses: FloatArray, speeds: FloatArray, goal: FloatArray, radius: float, v_max: float = 0.30
) -> FloatArray:
    """``encode_batch`` without obstacle points and without its input checks, for callers that
    hold finite float64 arrays of the right shapes already (the simulator, every step): the
    same numbers, bit for bit."""
    off = kernels.goal_offsets(poses, goal)
    angle = np.arctan2(off[1], off[0])  # numpy's, as in ``_encode_into``
    angle -= poses[:, 2]
    return kernels.goal_cells(poses, speeds, off, angle, radius, v_max)


def _encode_into(
    flat_out: FloatArray,
    poses: FloatArray,
    speeds: FloatArray,
    goal: FloatArray,
    points: FloatArray,
    radius: float,
    v_max: float,
) -> None:
    """Core of :func:`encode_batch`, writing into a C-contiguous (n * 21,) buffer.

    Points and goal are handled together in an (n, K + 1) table whose last column is the
    goal. Every op is elementwise over the whole batch, so a row's result does not depend on
    n (``encode`` == row of ``encode_batch``, bit for bit); transcendental functions only
    see contiguous arrays so numpy uses the same kernel for every n.
    """
    n, k = points.shape[:2]
    m = k + 1
    out = flat_out.reshape(n, N_CELLS)
    theta = np.ascontiguousarray(poses[:, 2])

    # Per-agent x, y, cos(theta), sin(theta), repeated over the m columns: (4, n, m).
    q = np.empty((4, n))
    q[:2] = poses[:, :2].T
    np.cos(theta, out=q[2])
    np.sin(theta, out=q[3])
    qm = np.repeat(q, m, axis=1).reshape(4, n, m)
    c, s = qm[2], qm[3]

    # World offsets d = P - (x, y): d[0] = dx, d[1] = dy, shape (2, n, m).
    work = np.empty((4, n, m))
    d, r = work[:2], work[2:]
    d[:, :, :k] = points.transpose(2, 0, 1)
    d[:, :, k] = goal[:, None]
    d -= qm[:2]
    # Head direction from the goal offsets (contiguous copies, (n,)).
    a = np.arctan2(d[1, :, k].copy(), d[0, :, k].copy())
    a -= theta

    # Rotate by -theta: r[0] = r_x = dx cos(-th) - dy sin(-th) = dx c + dy s,
    #                   r[1] = r_y = dx sin(-th) + dy cos(-th) = dy c - dx s.
    np.multiply(d, c, out=r)  # (dx c, dy c)
    t = d[::-1] * s  # (dy s, dx s)
    r[0] += t[0]
    r[1] -= t[1]

    # col = floor((r_x + R) / D), row = floor((r_y + R) / D), clamped to [0, 2].
    r += radius
    r /= 2.0 * radius / 3.0
    np.floor(r, out=r)
    np.clip(r, 0.0, 2.0, out=r)
    base, dump = _scatter_offsets(n, k)
    cell = r[1]
    cell *= 3.0
    cell += r[0]  # row * 3 + col (NaN for NaN rows)
    cell += base

    # Inclusive range test on the world offsets; NaN rows compare False and go to the dump.
    np.square(d, out=d)
    d2 = d[0]
    d2 += d[1]
    idx = np.where(d2 <= radius * radius, cell, dump).astype(np.intp)
    flat_out.fill(0.0)
    flat_out[idx] = 1.0

    # Head cells (overwriting the dump cell) and speed.
    out[:, HEAD.start] = np.sin(a)
    out[:, HEAD.start + 1] = np.cos(a)
    speed = out[:, SPEED]
    np.divide(speeds, v_max, out=speed)
    np.maximum(speed, 0.0, out=speed)
    np.minimum(speed, 1.0, out=speed)


def encode(
    pose: ArrayLike,
    speed: float,
    goal: ArrayLike,
    points: ArrayLike,
    *,
    radius: float = 1.0,
    v_max: float = 0.30,
) -> FloatArray:
    """Encode one agent.

    Args:
        pose: (3,) agent pose ``(x, y, heading)`` in the world frame.
        speed: agent speed in m/s.
        goal: (2,) goal position.
        points: (K, 2) obstacle points in world coordinates (K may be 0; an empty list is
            accepted); rows with NaN are ignored.
        radius: sensing radius R in metres (> 0).
        v_max: speed that maps to 1.0 (> 0).

    Returns:
        (21,) float64 array; see the module docstring for the layout.
    """
    pose = _as_float("pose", pose)
    if pose.shape != (3,):
        raise ValueError(f"pose must have shape (3,), got {pose.shape}")
    speed_arr = _as_float("speed", speed)
    if speed_arr.shape != ():
        raise ValueError(f"speed must be a scalar, got shape {speed_arr.shape}")
    goal = _as_float("goal", goal)
    if goal.shape != (2,):
        raise ValueError(f"goal must have shape (2,), got {goal.shape}")
    points = _as_float("points", points)
    if points.size == 0 and points.ndim == 1:
        points = points.reshape(0, 2)
    if points.ndim != 2 or points.shape[1] != 2:
        raise ValueError(f"points must have shape (K, 2), got {points.shape}")
    return encode_batch(
        pose[None, :],
        speed_arr[None],
        goal,
        points[None, :, :],
        radius=radius,
        v_max=v_max,
    )[0]
