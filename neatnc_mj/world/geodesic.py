"""The distance to the goal along the maze: a field over the floor, for a fitness that is not
deceptive where the goal lies behind a wall.

The robot's centre keeps ``RADIUS`` away from every wall, so walls are grown by it (boxes with
square corners: a little longer than the true rounded way around a corner, by at most
``(sqrt(2) - 1) RADIUS`` per corner). Shortest ways around boxes bend only at their corners, so
the distance from a point is the shortest of: straight to the goal if it sees it, or straight to
a corner it sees plus that corner's distance, the corners' distances coming from Dijkstra on the
visibility graph (corners and goal). That is exact for the grown boxes; it is evaluated at the
nodes of a ``RESOLUTION`` grid and interpolated bilinearly between them, so in an open arena it
equals the straight-line distance to within the grid's resolution. Computed once per maze
(about a second) and cached.
"""

from __future__ import annotations

import heapq
from functools import lru_cache

import numpy as np

from neatnc_mj.world.maze import Maze
from neatnc_mj.world.robot import RADIUS

RESOLUTION = 0.05
"""Grid step of the field (m)."""
GROWTH = RADIUS * 0.9
"""How far walls are grown (m): a little less than the robot's radius, so that a centre in
contact with a wall (the step it collides) still lies in the free space."""
_NUDGE = 1e-6


def _blocked(p: np.ndarray, q: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """(N,) whether the segment ``p``-``q`` (N, 2 each, or broadcastable) passes through the
    open interior of any box (B, 4: x0, y0, x1, y1) (Liang-Barsky slabs)."""
    p, q = np.broadcast_arrays(p, q)
    d = q - p
    out = np.zeros(p.shape[0], dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        for x0, y0, x1, y1 in boxes:
            lo = np.zeros(p.shape[0])
            hi = np.ones(p.shape[0])
            for axis, a, b in ((0, x0, x1), (1, y0, y1)):
                dd, pp = d[:, axis], p[:, axis]
                t1, t2 = (a - pp) / dd, (b - pp) / dd
                par = dd == 0
                inside = (pp > a) & (pp < b)
                tmin = np.where(par, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
                tmax = np.where(par, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
                lo = np.maximum(lo, tmin)
                hi = np.minimum(hi, tmax)
            out |= hi - lo > 1e-12
    return out


class GeodesicField:
    """Distance to the goal along the free floor of ``maze`` (m), for any points; with
    ``grid=False`` only the corners' graph is built (``exact`` works, calling does not)."""

    def __init__(
        self,
        maze: Maze,
        resolution: float = RESOLUTION,
        growth: float = GROWTH,
        grid: bool = True,
    ):
        self.maze, self.resolution = maze, resolution
        w, h = maze.size
        g = growth
        self.boxes = np.array([(b.x0 - g, b.y0 - g, b.x1 + g, b.y1 + g) for b in maze.walls])
        goal = np.asarray(maze.goal, dtype=np.float64)
        corners = np.array(
            [
                (x + sx * _NUDGE, y + sy * _NUDGE)
                for x0, y0, x1, y1 in self.boxes
                for (x, sx) in ((x0, -1), (x1, 1))
                for (y, sy) in ((y0, -1), (y1, 1))
            ]
        ).reshape(-1, 2)
        inside = (corners > 0).all(1) & (corners[:, 0] < w) & (corners[:, 1] < h)
        self.corners = corners[inside & ~self._in_wall(corners)]
        self.corner_dist = self._dijkstra(goal)
        self.goal = goal
        if not grid:
            return
        xs = np.arange(0.0, w + resolution / 2, resolution)
        ys = np.arange(0.0, h + resolution / 2, resolution)
        self.xs, self.ys = xs, ys
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        nodes = np.column_stack([gx.ravel(), gy.ravel()])
        self.grid = self._distances(nodes, goal).reshape(len(xs), len(ys))
        self._fill_blocked()

    def _in_wall(self, pts: np.ndarray) -> np.ndarray:
        b = self.boxes
        x, y = pts[:, :1], pts[:, 1:2]
        return ((x > b[:, 0]) & (x < b[:, 2]) & (y > b[:, 1]) & (y < b[:, 3])).any(1)

    def _dijkstra(self, goal: np.ndarray) -> np.ndarray:
        """Each corner's distance to the goal along the visibility graph (inf if none)."""
        pts = np.vstack([self.corners, goal[None]])
        n = len(pts)
        i, j = np.triu_indices(n, 1)
        free = ~_blocked(pts[i], pts[j], self.boxes)
        length = np.hypot(*(pts[i] - pts[j]).T)
        nbrs: list[list[tuple[float, int]]] = [[] for _ in range(n)]
        for a, b, d in zip(i[free], j[free], length[free], strict=True):
            nbrs[a].append((d, b))
            nbrs[b].append((d, a))
        dist = np.full(n, np.inf)
        dist[n - 1] = 0.0
        heap = [(0.0, n - 1)]
        while heap:
            d, a = heapq.heappop(heap)
            if d > dist[a]:
                continue
            for step, b in nbrs[a]:
                if d + step < dist[b]:
                    dist[b] = d + step
                    heapq.heappush(heap, (d + step, b))
        return dist[:-1]

    def _distances(self, pts: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Exact distances of ``pts`` (N, 2): the best of straight to the goal or via a corner."""
        best = np.where(_blocked(pts, goal[None], self.boxes), np.inf, np.hypot(*(pts - goal).T))
        for c, dc in zip(self.corners, self.corner_dist, strict=True):
            if not np.isfinite(dc):
                continue
            via = dc + np.hypot(*(pts - c).T)
            better = via < best
            if better.any():
                sel = np.flatnonzero(better)
                ok = ~_blocked(pts[sel], c[None], self.boxes)
                best[sel[ok]] = via[sel[ok]]
        return best

    def _fill_blocked(self) -> None:
        """Grid nodes inside grown walls (or cut off) take their nearest reachable node's
        value, so interpolation next to a wall stays finite."""
        from scipy.ndimage import distance_transform_edt

        bad = ~np.isfinite(self.grid)
        if bad.all():
            raise ValueError(f"maze {self.maze.name!r}: no floor reaches the goal")
        if bad.any():
            _, (ix, iy) = distance_transform_edt(bad, return_indices=True)
            self.grid = self.grid[ix, iy]

    def exact(self, xy: np.ndarray) -> np.ndarray:
        """Exact distances (m) of points ``xy`` (N, 2) on the grown walls, no grid (inf where
        the goal cannot be reached)."""
        return self._distances(np.atleast_2d(np.asarray(xy, dtype=np.float64)), self.goal)

    def __call__(self, xy: np.ndarray) -> np.ndarray:
        """Distances (m) of points ``xy`` (..., 2), bilinear between grid nodes."""
        xy = np.asarray(xy, dtype=np.float64)
        r = self.resolution
        fx = np.clip(xy[..., 0] / r, 0, len(self.xs) - 1.000001)
        fy = np.clip(xy[..., 1] / r, 0, len(self.ys) - 1.000001)
        ix, iy = fx.astype(np.intp), fy.astype(np.intp)
        tx, ty = fx - ix, fy - iy
        g = self.grid
        return (
            g[ix, iy] * (1 - tx) * (1 - ty)
            + g[ix + 1, iy] * tx * (1 - ty)
            + g[ix, iy + 1] * (1 - tx) * ty
            + g[ix + 1, iy + 1] * tx * ty
        )


@lru_cache(maxsize=4096)
def route_length(maze: Maze) -> float:
    """The length (m) of the shortest way of the robot's centre from the maze's start to its
    goal's centre (exact on the grown walls; a few milliseconds, no grid)."""
    return float(GeodesicField(maze, grid=False).exact(np.asarray(maze.start[:2]))[0])


@lru_cache(maxsize=256)
def field_for(maze: Maze) -> GeodesicField:
    """The field of ``maze``, computed once per process."""
    return GeodesicField(maze)
