"""Seeded mazes in the paper's style, and maze sets: names, files and ``random:N@SEED``.

A generated maze is the paper's 8 m x 6 m arena with its 0.2 m border, inner walls 0.2 m thick
laid on the lines of a coarse ``cols`` x ``rows`` grid: a random spanning tree of the grid's
cells (every cell reachable, one way between any two), with a fraction ``loops`` of the walls
it leaves removed again to make other ways. The start is at the centre of a cell at the end of
the grid's longest path, facing its way out, and the goal at the centre of the cell farthest
from it; the see zone is the goal's cell. Corridors are at least 1.0 m wide by construction (the
grid is refused if a cell would leave less); with ``corridor=W`` the cells are instead ``W`` plus a
wall's thickness wide and the arena is sized to the grid (narrow corridors, or grids too large
for the paper's arena at 1 m), never narrower than ``NARROWEST``. The goal is checked reachable by
the robot's
footprint (a 2 cm occupancy grid of the walls grown by the body radius). ``movers`` cylinders
glide to and fro inside cells that are neither the start's nor the goal's, off the walls (with
``on_route=1`` only in cells of the start's way to the goal: every episode must pass them).

Everything is drawn from ``numpy.random.default_rng(seed)``: the same seed and knobs give the
same maze on every machine. A generated maze's name is what makes it again: ``random@17`` (default
knobs) or ``random@17:cols=5:loops=0.25``; every command that takes a maze takes such a name.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from neatnc_mj.world.maze import (
    ARENA,
    GOAL_RADIUS,
    MOVER_RADIUS,
    ROBOT_RADIUS,
    WALL_THICKNESS,
    Maze,
    MazeError,
    Mover,
    Wall,
    load_maze,
    paper_maze,
)

SIZE = ARENA
BORDER = WALL_THICKNESS
THICK = WALL_THICKNESS
MIN_CORRIDOR = 1.0
"""Narrowest free passage (m) a generated maze in the paper's arena may have."""
NARROWEST = 2 * ROBOT_RADIUS + 0.2
"""Narrowest corridor (m) the ``corridor`` knob takes: the robot's 0.2 m footprint with 0.1 m to
spare on each side."""
MAX_GRID = 30
"""Columns or rows at most with the ``corridor`` knob."""
PREFIX = "random"


@dataclass(frozen=True)
class Knobs:
    """What shapes a generated maze (besides its seed)."""

    cols: int = 4
    rows: int = 3
    loops: float = 0.0
    """Fraction of the walls left by the spanning tree that are removed again."""
    movers: int = 0
    on_route: int = 0
    """1: the movers glide in cells of the start's route to the goal (each episode must pass
    them), not anywhere; 0 (the default): any cell but the start's and the goal's."""
    mover_speed: float = 1.0
    """A factor on the movers' drawn speeds (the same draws): below 1 slower movers, e.g. for a
    curriculum that meets slow movers first."""
    corridor: float = 0.0
    """0 (the default): the grid fills the paper's 8 x 6 m arena; W > 0: every cell is W m of
    floor plus a wall's thickness square, and the arena is the grid's size plus the border."""

    def size(self) -> tuple[float, float]:
        """The arena (m): the paper's, or the grid's with ``corridor``."""
        if not self.corridor:
            return SIZE
        pitch = self.corridor + THICK
        return round(self.cols * pitch + 2 * BORDER, 9), round(self.rows * pitch + 2 * BORDER, 9)

    def check(self) -> Knobs:
        if self.cols < 2 or self.rows < 1:
            raise MazeError(f"a generated maze needs cols >= 2 and rows >= 1, got {self}")
        if self.corridor:
            self._check_corridor()
        w, h = _cell_size(self.size(), self.cols, self.rows)
        if not self.corridor and min(w, h) - THICK < MIN_CORRIDOR:
            raise MazeError(
                f"a {self.cols} x {self.rows} grid leaves corridors of {min(w, h) - THICK:.2f} m, "
                f"under {MIN_CORRIDOR} m: use at most {_max_cells(0)} columns and "
                f"{_max_cells(1)} rows, or corridor=W to size the arena to the grid"
            )
        if not 0.0 <= self.loops <= 1.0:
            raise MazeError(f"loops must be a fraction in [0, 1], got {self.loops}")
        if not (0.0 < self.mover_speed <= 10.0):
            raise MazeError(f"mover_speed must be a factor in (0, 10], got {self.mover_speed}")
        if self.on_route not in (0, 1):
            raise MazeError(f"on_route must be 0 or 1, got {self.on_route}")
        if not 0 <= self.movers <= self.cols * self.rows - 2:
            raise MazeError(
                f"movers must be between 0 and {self.cols * self.rows - 2} (cells other than "
                f"the start's and the goal's), got {self.movers}"
            )
        if self.movers and _reach(w, h) <= 0:
            raise MazeError(
                f"cells of {w:.2f} x {h:.2f} m leave a {2 * MOVER_RADIUS} m mover no room to "
                "glide: use wider corridors or no movers"
            )
        return self

    def _check_corridor(self) -> None:
        if not (math.isfinite(self.corridor) and self.corridor >= NARROWEST):
            raise MazeError(
                f"corridor must be a width >= {NARROWEST:.1f} m (the robot's footprint with "
                f"0.1 m to spare each side), got {self.corridor}"
            )
        if max(self.cols, self.rows) > MAX_GRID or max(self.size()) > 100.0:
            raise MazeError(
                f"with corridor, at most {MAX_GRID} columns and rows and a 100 m arena, got "
                f"{self.cols} x {self.rows} of {self.corridor} m"
            )

    def suffix(self) -> str:
        """``:key=value`` for each knob that differs from the default."""
        base = Knobs()
        return "".join(
            f":{f.name}={getattr(self, f.name)}"
            for f in fields(self)
            if getattr(self, f.name) != getattr(base, f.name)
        )


def _inner(size: tuple[float, float] = SIZE) -> tuple[float, float, float, float]:
    return BORDER, BORDER, size[0] - BORDER, size[1] - BORDER


def _cell_size(size: tuple[float, float], cols: int, rows: int) -> tuple[float, float]:
    x0, y0, x1, y1 = _inner(size)
    return (x1 - x0) / max(cols, 1), (y1 - y0) / max(rows, 1)


def _reach(w: float, h: float) -> float:
    """How far a mover glides each way from its cell's centre (m), along the longer side."""
    return max(w, h) / 2 - THICK / 2 - MOVER_RADIUS - 0.1


def _max_cells(axis: int) -> int:
    x0, y0, x1, y1 = _inner()
    span = (x1 - x0, y1 - y0)[axis]
    return int(span // (MIN_CORRIDOR + THICK))


def generate(seed: int, knobs: Knobs | None = None) -> Maze:
    """The maze of ``seed`` and ``knobs`` (defaults: a 4 x 3 grid, no loops, no movers)."""
    k = (knobs or Knobs()).check()
    if not isinstance(seed, int | np.integer) or seed < 0:
        raise MazeError(f"a maze seed must be an integer >= 0, got {seed!r}")
    rng = np.random.default_rng(int(seed))
    cols, rows, size = k.cols, k.rows, k.size()
    n = cols * rows
    # every edge between neighbouring cells, then a random spanning tree (Kruskal)
    edges = [(c, c + 1) for c in range(n) if (c % cols) < cols - 1]
    edges += [(c, c + cols) for c in range(n - cols)]
    parent = list(range(n))

    def root(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    open_ = set()
    closed = []
    for e in (edges[i] for i in rng.permutation(len(edges))):
        ra, rb = root(e[0]), root(e[1])
        if ra != rb:
            parent[ra] = rb
            open_.add(e)
        else:
            closed.append(e)
    n_loops = round(k.loops * len(closed))
    for i in sorted(rng.choice(len(closed), n_loops, replace=False).tolist()) if n_loops else []:
        open_.add(closed[i])
    walls = _walls([e for e in edges if e not in open_], size, cols, rows)
    nbrs: dict[int, list[int]] = {c: [] for c in range(n)}
    for a, b in sorted(open_):
        nbrs[a].append(b)
        nbrs[b].append(a)
    # start: an end of the longest path (the farthest cell from a random one); goal: its far end
    far = _farthest(nbrs, int(rng.integers(n)))
    start_cell = far
    goal_cell = _farthest(nbrs, start_cell)
    route = _path(nbrs, start_cell, goal_cell)
    sx, sy = _centre(start_cell, size, cols, rows)
    nx, ny = _centre(route[1], size, cols, rows)
    heading = math.atan2(ny - sy, nx - sx)
    gx, gy = _centre(goal_cell, size, cols, rows)
    w, h = _cell_size(size, cols, rows)
    zone = (
        gx - w / 2 + THICK / 2,
        gy - h / 2 + THICK / 2,
        gx + w / 2 - THICK / 2,
        gy + h / 2 - THICK / 2,
    )
    cells = route[1:-1] if k.on_route else [c for c in range(n) if c not in (start_cell, goal_cell)]
    if k.movers > len(cells):
        raise MazeError(
            f"maze seed {seed}: {k.movers} movers on a route of {len(cells)} cells between the "
            "start and the goal: use fewer movers or on_route=0"
        )
    movers = _movers(rng, k.movers, cells, k)
    maze = Maze(
        name=f"{PREFIX}@{int(seed)}{k.suffix()}",
        size=size,
        walls=tuple(walls),
        start=(sx, sy, heading),
        goal=(gx, gy),
        goal_radius=GOAL_RADIUS,
        see_zone=zone,
        movers=tuple(movers),
    )
    if not reachable(maze):
        raise MazeError(f"generated maze {maze.name!r}: the goal is not reachable (a bug)")
    return maze


def _centre(c: int, size: tuple[float, float], cols: int, rows: int) -> tuple[float, float]:
    x0, y0, _, _ = _inner(size)
    w, h = _cell_size(size, cols, rows)
    return x0 + (c % cols + 0.5) * w, y0 + (c // cols + 0.5) * h


def _walls(
    closed: list[tuple[int, int]], size: tuple[float, float], cols: int, rows: int
) -> list[Wall]:
    """The border, and one wall per run of closed edges along a grid line (0.2 m thick, each
    end grown by half the thickness so that walls meeting at a grid point join)."""
    x0, y0, x1, y1 = _inner(size)
    w, h = _cell_size(size, cols, rows)
    t = THICK / 2
    out = [
        Wall(0.0, 0.0, size[0], BORDER),
        Wall(0.0, size[1] - BORDER, size[0], size[1]),
        Wall(0.0, BORDER, BORDER, size[1] - BORDER),
        Wall(size[0] - BORDER, BORDER, size[0], size[1] - BORDER),
    ]
    shut = set(closed)
    for i in range(1, cols):  # vertical line x = x0 + i w, between columns i-1 and i
        x = x0 + i * w
        runs = _runs([(r * cols + i - 1, r * cols + i) in shut for r in range(rows)])
        for a, b in runs:
            out.append(Wall(x - t, max(y0, y0 + a * h - t), x + t, min(y1, y0 + b * h + t)))
    for j in range(1, rows):  # horizontal line y = y0 + j h, between rows j-1 and j
        y = y0 + j * h
        runs = _runs([((j - 1) * cols + c, j * cols + c) in shut for c in range(cols)])
        for a, b in runs:
            out.append(Wall(max(x0, x0 + a * w - t), y - t, min(x1, x0 + b * w + t), y + t))
    return out


def _runs(flags: list[bool]) -> list[tuple[int, int]]:
    """(start, end) index ranges of the runs of True in ``flags``."""
    out, start = [], None
    for i, f in enumerate([*flags, False]):
        if f and start is None:
            start = i
        elif not f and start is not None:
            out.append((start, i))
            start = None
    return out


def _bfs(nbrs: dict[int, list[int]], a: int) -> dict[int, int]:
    dist, todo = {a: 0}, deque([a])
    while todo:
        c = todo.popleft()
        for d in nbrs[c]:
            if d not in dist:
                dist[d] = dist[c] + 1
                todo.append(d)
    return dist


def _farthest(nbrs: dict[int, list[int]], a: int) -> int:
    dist = _bfs(nbrs, a)
    return max(dist, key=lambda c: (dist[c], -c))


def _path(nbrs: dict[int, list[int]], a: int, b: int) -> list[int]:
    dist = _bfs(nbrs, b)
    path = [a]
    while path[-1] != b:
        path.append(min(nbrs[path[-1]], key=lambda c: (dist.get(c, 1 << 30), c)))
    return path


def _movers(rng: np.random.Generator, count: int, cells: list[int], k: Knobs) -> list[Mover]:
    """``count`` movers in distinct ``cells``, each gliding along its cell's longer side with
    0.1 m to spare from the cell's walls; speeds as the paper's (0.03-0.04 rad per step) times
    ``mover_speed``."""
    if not count:
        return []
    size = k.size()
    w, h = _cell_size(size, k.cols, k.rows)
    out = []
    for c in sorted(rng.choice(cells, count, replace=False).tolist()):
        cx, cy = _centre(c, size, k.cols, k.rows)
        along_x = bool(rng.integers(2)) if abs(w - h) < 1e-9 else w > h
        reach = (w if along_x else h) / 2 - THICK / 2 - MOVER_RADIUS - 0.1
        speed = float(rng.uniform(0.03, 0.04))
        speed = speed * k.mover_speed if k.mover_speed != 1.0 else speed
        out.append(
            Mover(cx, cy, MOVER_RADIUS, reach if along_x else 0.0, 0.0 if along_x else reach, speed)
        )
    return out


def reachable(maze: Maze, step: float = 0.02, radius: float = ROBOT_RADIUS) -> bool:
    """Whether a disc of ``radius`` (the robot's footprint) can drive from the start to the goal
    past the walls (movers ignored: they move): a ``step`` grid of the floor, cells within
    ``radius`` of a wall blocked, flood-filled from the start."""
    W, H = maze.size
    nx, ny = int(math.ceil(W / step)), int(math.ceil(H / step))
    xs = (np.arange(nx) + 0.5) * step
    ys = (np.arange(ny) + 0.5) * step
    free = np.ones((ny, nx), dtype=bool)
    r = radius
    for wl in maze.walls:
        dx = np.maximum(np.maximum(wl.x0 - xs, 0.0), xs - wl.x1)
        dy = np.maximum(np.maximum(wl.y0 - ys, 0.0), ys - wl.y1)
        free &= (dy[:, None] ** 2 + dx[None, :] ** 2) >= r * r

    from scipy.ndimage import label

    def cell(x: float, y: float) -> tuple[int, int]:
        return min(int(y / step), ny - 1), min(int(x / step), nx - 1)

    a, b = cell(*maze.start[:2]), cell(*maze.goal)
    parts, _ = label(free)  # 4-connected regions of free floor
    return bool(free[a] and parts[a] == parts[b])


# ---------------------------------------------------------------- names and sets


MAX_SET = 2000
"""The most generated mazes one set may hold (each takes about 14 ms to build)."""
MAX_SEED = 2**63 - 1


def _whole(text: str) -> bool:
    """Whether ``text`` is a whole number in ASCII digits (``str.isdigit`` also takes ``²``)."""
    return text.isascii() and text.isdigit() and int(text) <= MAX_SEED


def _knobs(parts: list[str], text: str) -> Knobs:
    kw: dict[str, object] = {}
    names = {f.name for f in fields(Knobs)}
    for p in parts:
        key, eq, value = p.partition("=")
        if not eq or key not in names:
            raise MazeError(
                f"bad knob {p!r} in {text!r}: use cols=N, rows=N, loops=F, movers=N, "
                "on_route=1, mover_speed=F or corridor=W, e.g. "
                "random:20@0:cols=5:loops=0.25"
            )
        try:
            real = key in ("loops", "mover_speed", "corridor")
            if not real and not _whole(value):
                raise ValueError(value)
            kw[key] = float(value) if real else int(value)
        except ValueError:
            raise MazeError(f"bad value {value!r} for {key} in {text!r}") from None
    return Knobs(**kw).check()  # type: ignore[arg-type]


def is_generated(name: str) -> bool:
    return str(name).startswith((PREFIX + "@", PREFIX + ":"))


def generated(name: str) -> Maze:
    """The maze a generated name (``random@SEED[:knob=value...]``) stands for."""
    head, *parts = str(name).split(":")
    _, _, seed = head.partition("@")
    if not _whole(seed):
        raise MazeError(
            f"bad generated maze {name!r}: use random@SEED with a whole number SEED < 2**63, "
            "e.g. random@17"
        )
    return generate(int(seed), _knobs(parts, name))


def set_names(spec: str) -> list[str]:
    """The names of a set spec's mazes, generated ones spelled out (``random:2@5`` is
    ``random@5, random@6``): comma-separated paper names, files, ``random@SEED`` and
    ``random:N@SEED`` (N generated mazes, seeds SEED, SEED+1, ...), each optionally with knobs
    (``random:20@0:cols=5:movers=2``). One-line ``MazeError`` for a malformed part."""
    out: list[str] = []
    parts = [p.strip() for p in str(spec).split(",")]
    if not any(parts):
        raise MazeError(f"empty maze set {spec!r}: give names, files or random:N@SEED")
    for p in parts:
        if not p:
            raise MazeError(f"empty part in maze set {spec!r}")
        if p.startswith(PREFIX + ":"):
            head, *knobs = p.split(":")[1:]
            count, at, seed = head.partition("@")
            if not (at and _whole(count) and _whole(seed) and int(count) > 0):
                raise MazeError(
                    f"bad part {p!r} in maze set {spec!r}: use random:N@SEED with N >= 1 "
                    "(whole numbers in ASCII digits), e.g. random:100@1000"
                )
            if int(count) > MAX_SET or int(seed) + int(count) > MAX_SEED:
                raise MazeError(
                    f"bad part {p!r} in maze set {spec!r}: at most {MAX_SET} generated mazes "
                    "in one set (they are built before anything runs)"
                )
            suffix = _knobs(knobs, p).suffix()
            out += [f"{PREFIX}@{int(seed) + i}{suffix}" for i in range(int(count))]
        else:
            out.append(p)
    return out


def resolve_maze(name_or_path: str | int | Path) -> Maze:
    """A paper maze by name or alias, a generated maze by name (``random@SEED[:knobs]``, see
    ``neatnc_mj.world.mazegen``), or a maze file by path."""
    s = str(name_or_path)
    if s.startswith("random@"):
        return generated(s)
    if s.endswith((".json", ".toml")) or Path(s).suffix:
        return load_maze(s)
    return paper_maze(s)


def maze_set(spec: str) -> list[Maze]:
    """The mazes of a set spec (``set_names``); a bad part gets a one-line ``MazeError``, and so
    do two parts whose mazes share a name (a run records its mazes by name)."""
    names = set_names(spec)
    mazes = [generated(n) if is_generated(n) else resolve_maze(n) for n in names]
    seen: dict[str, str] = {}
    for part, m in zip(names, mazes, strict=True):
        if m.name in seen:
            raise MazeError(
                f"maze set {spec!r}: {seen[m.name]!r} and {part!r} are both named {m.name!r}; "
                "give each maze its own name (a run records its mazes by name)"
            )
        seen[m.name] = part
    return mazes


def same_maze(a: Maze, b: Maze) -> bool:
    """Whether two mazes are the same task (names aside)."""
    da, db = a.to_dict(), b.to_dict()
    da.pop("name")
    db.pop("name")
    return da == db
