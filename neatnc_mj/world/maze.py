"""Mazes as data: walls, start, goal, see zone and movers, in metres in our right-handed frame.

The paper's pygame world is 800 x 600 px in screen coordinates (y down). We map 1 px = 1 cm
with ``x_m = px / 100`` and ``y_m = (600 - py) / 100``, so a top-down view looks like the
paper's figures. Movers keep the paper's formula, applied in our frame:
``centre = (cx + sin(phi) * range_x, cy + cos(phi) * range_y)``, phi growing by ``speed``
radians per control step (0.1 s). For the paper's one-axis movers this is the mirror image of
the paper's trajectory shifted by half a period, which has the same law under a uniform phase.
"""

from __future__ import annotations

import json
import math
import os
import stat
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from neatnc_mj.core.errors import NeatncError

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib

ROBOT_RADIUS = 0.10
ARENA = (8.0, 6.0)
"""The paper's 800 x 600 px arena (m): its mazes', and generated and imported mazes' default."""
WALL_THICKNESS = 0.2
"""The paper's walls and border, 20 px thick (m): generated mazes' too."""
GOAL_RADIUS = 0.20
"""The paper's goal radius (m), every maze's that does not say otherwise."""
MOVER_RADIUS = 0.15
"""The paper's usual mover, 15 px in radius (m): generated mazes' movers."""
MAX_SIZE = 1000.0
"""The largest arena side (m): a bound on what a maze file may ask MuJoCo to hold."""
WALL_MARGIN = 1.0
"""How far (m) a wall or a mover's centre may reach outside the arena (the paper's borders
overhang it by 0.1 m)."""
MAX_FILE_BYTES = 4_000_000
"""The largest maze file read (a generated maze is about 3 kB)."""
"""Body radius of the robot in metres (paper: 10 px)."""

PAPER_HEIGHT_PX = 600.0


class MazeError(NeatncError, ValueError):
    """A maze that cannot be used: bad file, bad field or impossible geometry."""


@dataclass(frozen=True)
class Wall:
    """An axis-aligned wall box, corners (x0, y0) - (x1, y1) in metres."""

    x0: float
    y0: float
    x1: float
    y1: float


@dataclass(frozen=True)
class Mover:
    """A moving cylinder: centre, radius and ranges in metres, speed in radians per step."""

    cx: float
    cy: float
    radius: float
    range_x: float
    range_y: float
    speed: float

    def position(self, phi: float) -> tuple[float, float]:
        """Centre of the mover at phase ``phi``."""
        x, y = mover_centres(self.cx, self.cy, self.range_x, self.range_y, np.float64(phi))
        return float(x), float(y)


def mover_centres(
    cx: Any, cy: Any, range_x: Any, range_y: Any, phase: Any, out: tuple | None = None
) -> tuple[Any, Any]:
    """The movers' law, the one every caller uses: the centre at phase ``phi`` is
    ``(cx + sin(phi) range_x, cy + cos(phi) range_y)`` (numbers or broadcasting arrays).
    ``out``: (x, y, scratch) arrays to compute into (scratch of ``phase``'s shape), the same
    operations without allocating (the simulator's every step)."""
    if out is None:
        return cx + np.sin(phase) * range_x, cy + np.cos(phase) * range_y
    x, y, s = out
    np.add(cx, np.multiply(np.sin(phase, out=s), range_x, out=s), out=x)
    np.add(cy, np.multiply(np.cos(phase, out=s), range_y, out=s), out=y)
    return x, y


def draw_phases(rng: np.random.Generator, n_movers: int) -> np.ndarray:
    """The movers' starting phases, the one draw every caller uses: uniform in [0, 2 pi)."""
    return rng.uniform(0.0, 2 * np.pi, n_movers)


def reset_phases(maze: Maze, seed: int) -> np.ndarray:
    """The phases ``MazeEnv.reset(seed=seed)`` draws in ``maze``: what every algorithm's
    evaluation episode ``seed`` meets."""
    return draw_phases(np.random.default_rng(seed), len(maze.movers))


@dataclass(frozen=True)
class Maze:
    """One navigation task: the arena, its walls, the start pose, the goal and the movers."""

    name: str
    size: tuple[float, float]
    walls: tuple[Wall, ...]
    start: tuple[float, float, float]
    goal: tuple[float, float]
    goal_radius: float
    see_zone: tuple[float, float, float, float]
    movers: tuple[Mover, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        validate(self)

    def to_dict(self) -> dict[str, Any]:
        """A plain dict, the layout of a maze file."""
        d = asdict(self)
        d["size"] = list(self.size)
        d["start"] = list(self.start)
        d["goal"] = list(self.goal)
        d["see_zone"] = list(self.see_zone)
        d["walls"] = [asdict(w) for w in self.walls]
        d["movers"] = [asdict(m) for m in self.movers]
        return d


def _px_box(x0: float, x1: float, y0: float, y1: float) -> tuple[float, float, float, float]:
    """A screen-px box (x0..x1, y0..y1) as metre corners (x0, y0, x1, y1) in our frame."""
    return (
        x0 / 100.0,
        (PAPER_HEIGHT_PX - y1) / 100.0,
        x1 / 100.0,
        (PAPER_HEIGHT_PX - y0) / 100.0,
    )


def _px_point(x: float, y: float) -> tuple[float, float]:
    return x / 100.0, (PAPER_HEIGHT_PX - y) / 100.0


_BORDERS_PX = [(-10, 790, 0, 20), (-10, 790, 580, 600), (0, 20, -10, 590), (780, 800, -10, 590)]

# name: (inner walls px (x0, x1, y0, y1), goal px, see zone px (x, y, w, h), movers px)
_PAPER_PX: dict[str, tuple[list, tuple, tuple, list]] = {
    "smaze": (
        [(0, 520, 210, 230), (260, 780, 410, 430)],
        (720, 505),
        (200, 430, 580, 150),
        [],
    ),
    "dynamic": (
        [],
        (720, 300),
        (630, 230, 150, 150),
        [
            (400, 80, 15, 60, 0, 0.04),
            (400, 520, 15, 60, 0, 0.04),
            (200, 250, 15, 60, 0, 0.04),
            (700, 180, 15, 60, 0, 0.04),
            (560, 300, 20, 0, 120, 0.03),
        ],
    ),
    "zigzag": (
        [(190, 210, 0, 440), (390, 410, 140, 580), (590, 610, 0, 440)],
        (720, 80),
        (610, 20, 170, 550),
        [(495, 350, 15, 60, 0, 0.03), (670, 470, 15, 80, 0, 0.03)],
    ),
}

PAPER_MAZES = tuple(_PAPER_PX)
ALIASES = {"1": "smaze", "2": "dynamic", "3": "zigzag", "s": "smaze", "s-maze": "smaze"}


def paper_maze(name: str | int) -> Maze:
    """One of the paper's three mazes by name (``smaze``, ``dynamic``, ``zigzag``) or 1, 2, 3."""
    key = ALIASES.get(str(name).lower(), str(name).lower())
    if key not in _PAPER_PX:
        raise MazeError(
            f"unknown maze {name!r}: choose one of {', '.join(PAPER_MAZES)} (or 1, 2, 3), "
            "or pass a maze file (.json or .toml)"
        )
    inner, goal, zone, movers = _PAPER_PX[key]
    walls = tuple(Wall(*_px_box(*b)) for b in _BORDERS_PX + inner)
    zx, zy, zw, zh = zone
    mv = tuple(
        Mover(*_px_point(x, y), r / 100.0, rx / 100.0, ry / 100.0, s)
        for x, y, r, rx, ry, s in movers
    )
    return Maze(
        name=key,
        size=ARENA,
        walls=walls,
        start=(*_px_point(80, 100), 0.0),
        goal=_px_point(*goal),
        goal_radius=GOAL_RADIUS,
        see_zone=_px_box(zx, zx + zw, zy, zy + zh),
        movers=mv,
    )


# ---------------------------------------------------------------- validation


def _box_disk_overlap(w: Wall, x: float, y: float, r: float) -> bool:
    dx = max(w.x0 - x, 0.0, x - w.x1)
    dy = max(w.y0 - y, 0.0, y - w.y1)
    return dx * dx + dy * dy < r * r


def validate(m: Maze) -> None:
    """Refuse impossible geometry with a message naming the maze and the field."""
    where = f"maze {m.name!r}"
    if not (m.name and len(m.name) <= 100 and m.name.isprintable()):
        raise MazeError(
            f"{where}: name must be 1 to 100 printable characters (no control characters)"
        )
    w_, h_ = m.size
    if not (0 < w_ <= MAX_SIZE and 0 < h_ <= MAX_SIZE):
        raise MazeError(
            f"{where}: size must be two lengths in metres, each in (0, {MAX_SIZE:g}], got {m.size}"
        )
    for i, w in enumerate(m.walls):
        if not (w.x1 > w.x0 and w.y1 > w.y0):
            raise MazeError(f"{where}: walls[{i}] needs x1 > x0 and y1 > y0, got {w}")
        if w.x1 <= 0 or w.y1 <= 0 or w.x0 >= w_ or w.y0 >= h_:
            raise MazeError(f"{where}: walls[{i}] lies outside the {w_} x {h_} m arena: {w}")
        m_ = WALL_MARGIN
        if w.x0 < -m_ or w.y0 < -m_ or w.x1 > w_ + m_ or w.y1 > h_ + m_:
            raise MazeError(
                f"{where}: walls[{i}] reaches more than {m_:g} m outside the {w_} x {h_} m "
                f"arena: {w}"
            )
    sx, sy, _ = m.start
    if not (0 <= sx <= w_ and 0 <= sy <= h_):
        raise MazeError(f"{where}: start ({sx}, {sy}) is outside the arena")
    for i, w in enumerate(m.walls):
        if _box_disk_overlap(w, sx, sy, ROBOT_RADIUS):
            raise MazeError(f"{where}: start ({sx}, {sy}) puts the robot inside walls[{i}]")
    gx, gy = m.goal
    if not (0 <= gx <= w_ and 0 <= gy <= h_):
        raise MazeError(f"{where}: goal ({gx}, {gy}) is outside the arena")
    if not 0 < m.goal_radius <= max(w_, h_):
        raise MazeError(
            f"{where}: goal_radius must be positive and within the arena, got {m.goal_radius}"
        )
    if math.hypot(sx - gx, sy - gy) < m.goal_radius + ROBOT_RADIUS:
        raise MazeError(
            f"{where}: the goal (radius {m.goal_radius} m) covers the start ({sx}, {sy}): every "
            "robot would arrive at step 0; move the goal or shrink goal_radius"
        )
    for i, w in enumerate(m.walls):
        if w.x0 <= gx <= w.x1 and w.y0 <= gy <= w.y1:
            raise MazeError(f"{where}: goal ({gx}, {gy}) is inside walls[{i}]")
    zx0, zy0, zx1, zy1 = m.see_zone
    if not (zx1 > zx0 and zy1 > zy0):
        raise MazeError(f"{where}: see_zone needs x1 > x0 and y1 > y0, got {m.see_zone}")
    for i, mv in enumerate(m.movers):
        if not mv.radius > 0:
            raise MazeError(f"{where}: movers[{i}].radius must be positive, got {mv.radius}")
        if mv.range_x < 0 or mv.range_y < 0:
            raise MazeError(f"{where}: movers[{i}] ranges must be >= 0, got {mv}")
        big = max(w_, h_)
        if not (
            -WALL_MARGIN <= mv.cx <= w_ + WALL_MARGIN
            and -WALL_MARGIN <= mv.cy <= h_ + WALL_MARGIN
            and mv.range_x <= big
            and mv.range_y <= big
            and mv.radius <= big
        ):
            raise MazeError(
                f"{where}: movers[{i}] must move within the arena (centre inside it, ranges and "
                f"radius at most {big:g} m), got {mv}"
            )
        if not (math.isfinite(mv.speed) and abs(mv.speed) <= math.pi):
            raise MazeError(
                f"{where}: movers[{i}].speed must be a number of radians per step in "
                f"[-pi, pi], got {mv.speed}"
            )
        # a mover that covers the start at every phase makes every robot collide at step 0
        phi = np.linspace(0.0, 2 * np.pi, 721)
        x, y = mover_centres(mv.cx, mv.cy, mv.range_x, mv.range_y, phi)
        gap = np.hypot(x - sx, y - sy)
        if gap.max() < mv.radius + ROBOT_RADIUS:
            raise MazeError(
                f"{where}: movers[{i}] covers the start ({sx}, {sy}) at every phase (its centre "
                f"stays within {gap.max():.3f} m of it, less than its radius plus the robot's "
                f"{mv.radius + ROBOT_RADIUS:.2f} m): every robot would collide at once; move the "
                "start or the mover"
            )


# ---------------------------------------------------------------- files


def _floats(v: Any, n: int, fld: str) -> tuple[float, ...]:
    if not isinstance(v, list | tuple) or len(v) != n:
        raise MazeError(f"{fld} must be a list of {n} numbers, got {v!r}")
    try:
        out = tuple(float(x) for x in v)
    except (TypeError, ValueError, OverflowError):
        raise MazeError(f"{fld} must be a list of {n} numbers, got {v!r}") from None
    if not all(math.isfinite(x) for x in out) or any(isinstance(x, bool) for x in v):
        raise MazeError(f"{fld} must be a list of {n} finite numbers, got {v!r}")
    return out


def _record(cls: type, v: Any, fld: str) -> Any:
    names = list(cls.__dataclass_fields__)
    if not isinstance(v, dict):
        raise MazeError(f"{fld} must be a table with keys {', '.join(names)}, got {v!r}")
    unknown = set(v) - set(names)
    if unknown:
        raise MazeError(f"{fld} has unknown key(s) {', '.join(sorted(unknown))}")
    missing = [k for k in names if k not in v]
    if missing:
        raise MazeError(f"{fld} is missing key(s) {', '.join(missing)}")
    return cls(*_floats([v[k] for k in names], len(names), fld))


_REQUIRED = ("name", "size", "walls", "start", "goal", "goal_radius", "see_zone")


def maze_from_dict(d: Any, where: str = "maze") -> Maze:
    """Build a Maze from a parsed file, naming the field of any problem."""
    if not isinstance(d, dict):
        raise MazeError(f"{where}: the top level must be a table of maze fields")
    unknown = set(d) - set(_REQUIRED) - {"movers"}
    if unknown:
        raise MazeError(f"{where}: unknown field(s) {', '.join(sorted(unknown))}")
    missing = [k for k in _REQUIRED if k not in d]
    if missing:
        raise MazeError(f"{where}: missing field(s) {', '.join(missing)}")
    try:
        walls = d["walls"]
        movers = d.get("movers", [])
        if not isinstance(walls, list):
            raise MazeError("walls must be a list of tables {x0, y0, x1, y1}")
        if not isinstance(movers, list):
            raise MazeError("movers must be a list of tables")
        return Maze(
            name=str(d["name"]),
            size=_floats(d["size"], 2, "size"),
            walls=tuple(_record(Wall, w, f"walls[{i}]") for i, w in enumerate(walls)),
            start=_floats(d["start"], 3, "start"),
            goal=_floats(d["goal"], 2, "goal"),
            goal_radius=_floats([d["goal_radius"]], 1, "goal_radius")[0],
            see_zone=_floats(d["see_zone"], 4, "see_zone"),
            movers=tuple(_record(Mover, m, f"movers[{i}]") for i, m in enumerate(movers)),
        )
    except MazeError as e:
        raise MazeError(f"{where}: {e}") from None


def _read_small(p: Path) -> bytes:
    """The bytes of ``p`` if it is a regular file of at most ``MAX_FILE_BYTES``; a FIFO, a device
    or a huge file is refused without reading it (so nothing hangs or fills memory)."""
    fd = os.open(p, os.O_RDONLY | os.O_NONBLOCK)
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise MazeError(f"{p}: not a regular file; a maze file is JSON or TOML")
        if st.st_size > MAX_FILE_BYTES:
            raise MazeError(
                f"{p}: {st.st_size:,} bytes is too large for a maze file (at most "
                f"{MAX_FILE_BYTES:,})"
            )
        with os.fdopen(os.dup(fd), "rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)
    finally:
        os.close(fd)
    if len(data) > MAX_FILE_BYTES:
        raise MazeError(f"{p}: too large for a maze file (at most {MAX_FILE_BYTES:,} bytes)")
    return data


def load_maze(path: str | Path) -> Maze:
    """Read a maze from a hand-written ``.json`` or ``.toml`` file."""
    p = Path(path)
    if p.suffix not in (".json", ".toml"):
        raise MazeError(f"{p}: a maze file must end in .json or .toml")
    try:
        text = _read_small(p).decode("utf-8")
    except OSError as e:
        raise MazeError(f"{p}: cannot read maze file ({e.strerror})") from None
    except UnicodeDecodeError:
        raise MazeError(f"{p}: not a text file (not UTF-8); a maze file is JSON or TOML") from None
    try:
        d = json.loads(text) if p.suffix == ".json" else tomllib.loads(text)
    except (json.JSONDecodeError, tomllib.TOMLDecodeError) as e:
        raise MazeError(f"{p}: not valid {p.suffix[1:].upper()}: {e}") from None
    except RecursionError:
        raise MazeError(f"{p}: nested too deeply to be a maze file") from None
    return maze_from_dict(d, str(p))


def save_maze(maze: Maze, path: str | Path) -> None:
    """Write a maze as ``.json`` or ``.toml``, atomically."""
    from neatnc_mj.core.io import write_atomic

    p = Path(path)
    d = maze.to_dict()
    if p.suffix == ".json":
        text = json.dumps(d, indent=2) + "\n"
    elif p.suffix == ".toml":
        text = tomli_w.dumps(d)
    else:
        raise MazeError(f"{p}: a maze file must end in .json or .toml")
    write_atomic(p, text)
