"""Exact border-cell occupancy: which of an agent's 3 x 3 cells a box or a disc enters within R.

The paper's definition: a border cell fires "if a static wall or dynamic obstacle occupies its
area within the sensor radius R". Here that is computed exactly in 2D, with no sampling and no
occlusion: cell ``S`` (a square of side 2R/3 in the agent frame), the disc ``D`` of radius R
around the agent and an obstacle ``O`` (a rotated box, possibly degenerate: a segment or a point;
or a disc) fire together when ``S ∩ O ∩ D`` is not empty, that is when the point of ``S ∩ O``
nearest the agent is within R.

That nearest point is one of a few candidates, all of which are tested for feasibility (in S and
in O, with ``EPS`` to spare) and distance:

* the agent itself, and its projections onto the edge lines of S and of O;
* the corners of S and of O, and the crossings of O's edges (or circle) with the grid lines;
* for a disc, the point of its circle nearest the agent.

The minimum of the distance over a convex polygon is at an inner point only if that point is the
agent, else on an edge: at an edge's end (a corner of ``S ∩ O``) or at the foot of the
perpendicular from the agent; on a circular arc it is at an end or at the circle's nearest point.
So the candidates always contain the true nearest point: the test is exact up to ``EPS``.

Cell ``row * 3 + col`` with col 0 behind, col 2 ahead, row 0 right, row 2 left, as in
``neatnc_mj.physics.sensing.cells``.
"""

from __future__ import annotations

import numpy as np

from neatnc_mj.physics.kernels import segments_border

EPS = 1e-9
"""Tolerance (m) of the feasibility tests: a shape touching a cell's edge fires both cells."""


def _grid(radius: float) -> np.ndarray:
    """The 4 grid lines (m) of the 3 x 3 cells along either axis of the agent frame."""
    return radius * np.array([-1.0, -1.0 / 3.0, 1.0 / 3.0, 1.0])


def _square_candidates(radius: float) -> np.ndarray:
    """(9, 9, 2) for each cell: the agent, its feet on the cell's 4 edge lines and the cell's 4
    corners, NaN where such a point is outside the cell or beyond R (depends on R only)."""
    g = _grid(radius)
    out = np.full((9, 9, 2), np.nan)
    for r in range(3):
        for c in range(3):
            x0, x1, y0, y1 = g[c], g[c + 1], g[r], g[r + 1]
            pts = np.array(
                [
                    [0, 0],
                    [x0, 0],
                    [x1, 0],
                    [0, y0],
                    [0, y1],
                    [x0, y0],
                    [x1, y0],
                    [x0, y1],
                    [x1, y1],
                ],
                dtype=np.float64,
            )
            inside = (
                (pts[:, 0] >= x0 - EPS)
                & (pts[:, 0] <= x1 + EPS)
                & (pts[:, 1] >= y0 - EPS)
                & (pts[:, 1] <= y1 + EPS)
                & (np.hypot(pts[:, 0], pts[:, 1]) <= radius + EPS)
            )
            pts[~inside] = np.nan
            out[r * 3 + c] = pts
    return out


def _to_agent(poses: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """World points ``xy`` (P, 2) into the frames of ``poses`` (P, 3)."""
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    dx, dy = xy[:, 0] - poses[:, 0], xy[:, 1] - poses[:, 1]
    return np.stack([dx * c + dy * s, dy * c - dx * s], -1)


def _fire(cand: np.ndarray, ok: np.ndarray, grid: np.ndarray, radius: float) -> np.ndarray:
    """(P, 9): cells holding a feasible candidate (P, K, 2) within R; ``ok`` (P, K) feasible.

    A candidate lies in one cell, or in two or four where it is within ``EPS`` of a grid line
    (closed cells): its lowest and highest column and row are scattered into the output."""
    x, y = cand[..., 0], cand[..., 1]
    ok = ok & (x * x + y * y <= (radius + EPS) ** 2)
    side = (grid[-1] - grid[0]) / 3.0
    with np.errstate(invalid="ignore"):
        cols = [np.clip(np.floor((x - grid[0] + e) / side), 0, 2) for e in (-EPS, EPS)]
        rows = [np.clip(np.floor((y - grid[0] + e) / side), 0, 2) for e in (-EPS, EPS)]
    p = len(cand)
    out = np.zeros((p, 10))
    base = np.arange(p)[:, None] * 10
    for c in cols:
        for r in rows:
            idx = np.where(ok, r * 3 + c, 9.0)
            out.reshape(-1)[(base + idx).astype(np.intp)] = 1.0
    return out[:, :9] > 0


def _lines_cross_grid(q: np.ndarray, e: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Points (P, L * 8, 2) where lines (point ``q``, direction ``e``; (P, L, 2)) cross the 4
    vertical and 4 horizontal grid lines; NaN where a line is parallel to a grid line."""
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = (grid - q[..., 0, None]) / e[..., 0, None]  # (P, L, 4)
        ty = (grid - q[..., 1, None]) / e[..., 1, None]
    t = np.concatenate([tx, ty], -1)
    t[~np.isfinite(t)] = np.nan
    pts = q[..., None, :] + t[..., None] * e[..., None, :]  # (P, L, 8, 2)
    return pts.reshape(len(q), -1, 2)


def boxes_fire(
    poses: np.ndarray, boxes: np.ndarray, radius: float, square: np.ndarray | None = None
) -> np.ndarray:
    """(P, 9) bool: the cells of agent ``poses[p]`` that box ``boxes[p]`` enters within R.

    ``boxes`` (P, 5): centre x, y, half extents hx, hy >= 0 (either may be 0: a segment or a
    point) and yaw (rad), in the world frame; one box per pose (pairs, not a product).
    """
    grid = _grid(radius)
    square = _square_candidates(radius) if square is None else square
    c = _to_agent(poses, boxes[:, :2])  # (P, 2)
    a = boxes[:, 4] - poses[:, 2]
    u = np.stack([np.cos(a), np.sin(a)], -1)
    v = np.stack([-u[:, 1], u[:, 0]], -1)
    hx, hy = boxes[:, 2, None], boxes[:, 3, None]

    def in_box(p: np.ndarray) -> np.ndarray:
        dx, dy = p[..., 0] - c[:, 0, None], p[..., 1] - c[:, 1, None]
        du = np.abs(dx * u[:, 0, None] + dy * u[:, 1, None])
        dv = np.abs(dx * v[:, 0, None] + dy * v[:, 1, None])
        return (du <= hx + EPS) & (dv <= hy + EPS)

    # edge lines: through c +- hx u along v, and through c +- hy v along u
    q = np.stack([c + hx * u, c - hx * u, c + hy * v, c - hy * v], 1)  # (P, 4, 2)
    e = np.stack([v, v, u, u], 1)
    foot = q - np.einsum("pli,pli->pl", q, e)[..., None] * e
    corners = c[:, None, :] + np.stack(
        [hx * u + hy * v, hx * u - hy * v, -hx * u + hy * v, -hx * u - hy * v], 1
    )
    own = np.concatenate([corners, foot, _lines_cross_grid(q, e, grid)], 1)
    fire = _fire(own, in_box(own), grid, radius)
    sq = square.reshape(-1, 2)
    sq_in = in_box(np.broadcast_to(sq, (len(c), *sq.shape))) & ~np.isnan(sq[:, 0])
    return fire | sq_in.reshape(len(c), 9, 9).any(-1)


def discs_fire(
    poses: np.ndarray, discs: np.ndarray, radius: float, square: np.ndarray | None = None
) -> np.ndarray:
    """(P, 9) bool: the cells of agent ``poses[p]`` that disc ``discs[p]`` (centre x, y and
    radius >= 0 in the world frame; 0 is a point) enters within R."""
    grid = _grid(radius)
    square = _square_candidates(radius) if square is None else square
    c = _to_agent(poses, discs[:, :2])
    rho = discs[:, 2]
    # the circle's point nearest the agent
    n = np.hypot(c[:, 0], c[:, 1])
    w = np.where(n[:, None] > 0, -c / np.where(n > 0, n, 1.0)[:, None], [1.0, 0.0])
    near = c + rho[:, None] * w
    # the circle crossing the vertical (x = g) and horizontal (y = g) grid lines
    with np.errstate(invalid="ignore"):
        hx = np.sqrt(rho[:, None] ** 2 - (grid - c[:, 0, None]) ** 2)  # (P, 4)
        hy = np.sqrt(rho[:, None] ** 2 - (grid - c[:, 1, None]) ** 2)
    gx = np.broadcast_to(grid, hx.shape)
    cross = np.concatenate(
        [
            np.stack([gx, c[:, 1, None] + hx], -1),
            np.stack([gx, c[:, 1, None] - hx], -1),
            np.stack([c[:, 0, None] + hy, gx], -1),
            np.stack([c[:, 0, None] - hy, gx], -1),
        ],
        1,
    )  # (P, 16, 2)
    own = np.concatenate([near[:, None, :], cross], 1)

    def in_disc(p: np.ndarray) -> np.ndarray:
        dx, dy = p[..., 0] - c[:, 0, None], p[..., 1] - c[:, 1, None]
        return dx * dx + dy * dy <= (rho[:, None] + EPS) ** 2

    fire = _fire(own, in_disc(own), grid, radius)
    sq = square.reshape(-1, 2)
    sq_in = in_disc(np.broadcast_to(sq, (len(c), *sq.shape))) & ~np.isnan(sq[:, 0])
    return fire | sq_in.reshape(len(c), 9, 9).any(-1)


def segments_fire(poses: np.ndarray, ends: np.ndarray, radius: float) -> np.ndarray:
    """(P, 9) bool: the cells of agent ``poses[p]`` that segment ``ends[p]`` (x0, y0, x1, y1 in the
    world frame; equal ends are a point) enters within R: the same test as ``boxes_fire`` on a box
    of zero width, in fewer steps.

    The segment is clipped to each cell's square, grown by ``EPS`` (Liang-Barsky, per column and
    per row); a cell fires when the clipped piece's point nearest the agent is within R + EPS."""
    a = _to_agent(poses, ends[:, :2])
    d = _to_agent(poses, ends[:, 2:]) - a
    g = _grid(radius)
    lo, hi = g[:-1] - EPS, g[1:] + EPS  # (3,) the cells' spans along either axis

    def span(a1: np.ndarray, d1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(P, 3) the parameter interval of the segment inside each column (row) strip."""
        flat = d1 == 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (lo - a1[:, None]) / d1[:, None]
            t2 = (hi - a1[:, None]) / d1[:, None]
        inside = (a1[:, None] >= lo) & (a1[:, None] <= hi)
        t_in = np.where(flat[:, None], np.where(inside, 0.0, np.inf), np.minimum(t1, t2))
        t_out = np.where(flat[:, None], np.where(inside, 1.0, -np.inf), np.maximum(t1, t2))
        return t_in, t_out

    xin, xout = span(a[:, 0], d[:, 0])
    yin, yout = span(a[:, 1], d[:, 1])
    t0 = np.maximum(np.maximum(yin[:, :, None], xin[:, None, :]), 0.0)  # (P, row, col)
    t1 = np.minimum(np.minimum(yout[:, :, None], xout[:, None, :]), 1.0)
    dd = (d * d).sum(1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_near = np.where(dd > 0.0, -(a * d).sum(1) / dd, 0.0)[:, None, None]
    t = np.minimum(np.maximum(t_near, t0), t1)
    with np.errstate(invalid="ignore"):  # inf * 0 where a point misses a strip: not fired
        x = a[:, 0, None, None] + t * d[:, 0, None, None]
        y = a[:, 1, None, None] + t * d[:, 1, None, None]
    return ((t0 <= t1) & (x * x + y * y <= (radius + EPS) ** 2)).reshape(-1, 9)


def box_distance(xy: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """(n, B) distance (m) from points ``xy`` (n, 2) to boxes (B, 5) (0 inside)."""
    d = xy[:, None, :] - boxes[None, :, :2]
    c, s = np.cos(boxes[:, 4]), np.sin(boxes[:, 4])
    lx = np.abs(d[..., 0] * c + d[..., 1] * s) - boxes[:, 2]
    ly = np.abs(d[..., 1] * c - d[..., 0] * s) - boxes[:, 3]
    return np.hypot(np.maximum(lx, 0.0), np.maximum(ly, 0.0))


def box_ends(boxes: np.ndarray) -> np.ndarray | None:
    """(B, 4) the end points of boxes of zero width (segments), None if any box has width."""
    x, y, hx, hy, yaw = np.asarray(boxes, dtype=np.float64).reshape(-1, 5).T
    if (np.minimum(hx, hy) > 0).any():
        return None
    h = np.maximum(hx, hy)
    a = np.where(hx >= hy, yaw, yaw + np.pi / 2)
    ux, uy = h * np.cos(a), h * np.sin(a)
    return np.stack([x - ux, y - uy, x + ux, y + uy], -1)


class Occupancy:
    """Border grids of many agents against fixed boxes and moving discs, exactly."""

    def __init__(self, boxes: np.ndarray, radius: float = 1.0) -> None:
        self.boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 5)
        self.radius = float(radius)
        self._square = _square_candidates(self.radius)
        self._grid = _grid(self.radius)
        self._ends = box_ends(self.boxes)
        """Walls of zero width (the ``spine`` model) as segments: the faster, equal test."""

    def __setstate__(self, state: dict) -> None:
        """Unpickle, filling what older versions did not keep (a PPO checkpoint's simulator)."""
        self.__dict__.update(state)
        self._grid = _grid(self.radius)

    @property
    def segments(self) -> bool:
        """Whether every box is a segment (zero width): then ``points_border`` applies."""
        return self._ends is not None

    def points_border(
        self, poses: np.ndarray, points: np.ndarray, compiled: bool = True
    ) -> np.ndarray:
        """``border`` where every box is a segment and every disc a point (the ``spine`` model):
        ``points`` (M, 2) or (n, M, 2). Compiled (``neatnc_mj.physics.kernels``) unless
        ``compiled`` is
        False: the numpy reference, equal to it."""
        if not compiled:
            discs = np.concatenate([points, np.zeros((*points.shape[:-1], 1))], -1)
            return self.border(poses, discs)
        n = len(poses)
        pts = points if points.ndim == 3 else np.broadcast_to(points, (n, *points.shape))
        return segments_border(poses, self._ends, pts, self._grid, self.radius)

    def points_border_apart(
        self, poses: np.ndarray, points: np.ndarray, mover_value: float
    ) -> np.ndarray:
        """``points_border`` where a cell that only the ``points`` (the movers) occupy reads
        ``mover_value`` instead of 1: the walls' grid and the movers' grid, each compiled."""
        n = len(poses)
        pts = points if points.ndim == 3 else np.broadcast_to(points, (n, *points.shape))
        walls = segments_border(poses, self._ends, pts[:, :0], self._grid, self.radius)
        movers = segments_border(poses, self._ends[:0], pts, self._grid, self.radius)
        return np.maximum(walls, mover_value * movers)

    def border(self, poses: np.ndarray, discs: np.ndarray) -> np.ndarray:
        """(n, 9) float 0/1 border grids of ``poses`` (n, 3); ``discs`` (M, 3) shared by every
        agent or (n, M, 3) per agent: centre x, y and radius of each moving disc."""
        poses = np.asarray(poses, dtype=np.float64)
        n, r = len(poses), self.radius
        out = np.zeros(n * 9)
        # (agent, segment) pairs of walls and point movers go through one test together
        seg_ai, seg_ends = [], []
        ai, bi = np.nonzero(box_distance(poses[:, :2], self.boxes) <= r + EPS)
        if len(ai):
            if self._ends is not None:
                seg_ai.append(ai)
                seg_ends.append(self._ends[bi])
            else:
                self._scatter(out, ai, boxes_fire(poses[ai], self.boxes[bi], r, self._square))
        discs = np.asarray(discs, dtype=np.float64)
        if discs.size:
            dd = discs if discs.ndim == 3 else np.broadcast_to(discs, (n, *discs.shape))
            gap = np.hypot(*(dd[..., :2] - poses[:, None, :2]).transpose(2, 0, 1)) - dd[..., 2]
            ai, di = np.nonzero(gap <= r + EPS)
            if len(ai):
                dp = dd[ai, di]
                if (dp[:, 2] == 0.0).all():  # points (the spine model's movers): as segments
                    seg_ai.append(ai)
                    seg_ends.append(np.concatenate([dp[:, :2], dp[:, :2]], 1))
                else:
                    self._scatter(out, ai, discs_fire(poses[ai], dp, r, self._square))
        if seg_ai:
            ai = np.concatenate(seg_ai) if len(seg_ai) > 1 else seg_ai[0]
            ends = np.concatenate(seg_ends) if len(seg_ends) > 1 else seg_ends[0]
            self._scatter(out, ai, segments_fire(poses[ai], ends, r))
        return out.reshape(n, 9)

    @staticmethod
    def _scatter(out: np.ndarray, ai: np.ndarray, fire: np.ndarray) -> None:
        p, k = np.nonzero(fire)
        out[ai[p] * 9 + k] = 1.0
