"""Text mazes from elsewhere: DeepMind Lab's format (``labmaze``'s entity layer) as a maze file.

The text is a grid of characters, one row per line, the first line the top (north) of the arena:

* ``*`` a wall cell; a space or ``.`` a floor cell;
* ``P`` a spawn point and ``G`` a goal (labmaze places several of each: the first ``P`` in
  reading order is the start, and the ``G`` farthest from it along the maze is the goal; the
  others are floor).

Every cell becomes a square of side ``s``: the largest that fits the grid in the arena (the
paper's 8 x 6 m by default), or ``min_corridor`` (1 m) if that is larger, so that a one-cell
corridor is never narrower than a generated maze's; the arena is then the grid times ``s``.
Runs of wall cells become wall boxes. The start faces the first step of the way to the goal; the
goal zone is its cell. The result is a ``Maze``, written as a maze file that every command loads.

DeepMind Lab's walls are whole cells; our robot, its border cells and the generated mazes assume
thin walls (0.2 m). With ``thin=True`` a maze laid out as labmaze lays them (odd rows and
columns, walls on the even lines and corridors and rooms on the odd ones) keeps its topology at
our scale: the even lines become 0.2 m wide (``WALL_THICKNESS``: the walls there are thin boxes,
the floor there a door's or a room's strip) and the odd ones ``c`` wide, the largest that fits the
arena or ``min_corridor`` if that is larger. A wall cell on an odd row and column (labmaze fills
dead ends with them) becomes a ``c`` x ``c`` block.
"""

from __future__ import annotations

import math
from collections import deque
from pathlib import Path

from neatnc_mj.world.maze import (
    ARENA,
    GOAL_RADIUS,
    WALL_THICKNESS,
    Maze,
    MazeError,
    Wall,
    _read_small,
)
from neatnc_mj.world.mazegen import reachable

WALL = "*"
FLOOR = " ."
SPAWN = "P"
GOAL = "G"
MAX_CELLS = 200
"""Rows or columns at most: a larger grid is not a maze for this robot."""


def parse_grid(text: str, where: str = "maze text") -> list[str]:
    """The rows of a text maze, checked: equal lengths, known characters, one spawn at least
    and a goal at least; a one-line ``MazeError`` otherwise."""
    rows = [r.rstrip("\r") for r in text.split("\n")]
    while rows and not rows[-1].strip():
        rows.pop()
    while rows and not rows[0].strip():
        rows.pop(0)
    if not rows:
        raise MazeError(f"{where}: no maze in it (expected rows of '*', ' ', '.', 'P', 'G')")
    width = max(len(r) for r in rows)
    if len(rows) > MAX_CELLS or width > MAX_CELLS:
        raise MazeError(
            f"{where}: {len(rows)} rows x {width} columns, at most {MAX_CELLS} x {MAX_CELLS}"
        )
    rows = [r.ljust(width) for r in rows]  # labmaze pads; an editor may strip trailing spaces
    allowed = set(WALL + FLOOR + SPAWN + GOAL)
    for i, r in enumerate(rows):
        bad = sorted(set(r) - allowed)
        if bad:
            raise MazeError(
                f"{where}: line {i + 1} holds {''.join(bad)!r}; a DeepMind Lab text maze has "
                "only '*' (wall), ' ' or '.' (floor), 'P' (spawn) and 'G' (goal)"
            )
    text_all = "".join(rows)
    for ch, what in ((SPAWN, "spawn point"), (GOAL, "goal")):
        if ch not in text_all:
            raise MazeError(f"{where}: no {what} ({ch!r}) in the maze")
    return rows


def _bfs(rows: list[str], start: tuple[int, int]) -> dict[tuple[int, int], tuple[int, int] | None]:
    """Every floor cell reachable from ``start`` (4-connected), with its predecessor."""
    prev: dict[tuple[int, int], tuple[int, int] | None] = {start: None}
    todo = deque([start])
    while todo:
        r, c = todo.popleft()
        for dr, dc in ((0, 1), (-1, 0), (0, -1), (1, 0)):
            n = (r + dr, c + dc)
            if (
                0 <= n[0] < len(rows)
                and 0 <= n[1] < len(rows[0])
                and rows[n[0]][n[1]] != WALL
                and n not in prev
            ):
                prev[n] = (r, c)
                todo.append(n)
    return prev


def _wall_boxes(rows: list[str]) -> list[tuple[int, int, int, int]]:
    """Runs of wall cells in each row (row, first col, last col + 1), merged down the rows
    where the same run repeats: (row0, row1, col0, col1) cell ranges."""
    open_runs: dict[tuple[int, int], int] = {}  # (c0, c1) -> first row of the run
    out = []
    for r, line in enumerate([*rows, " " * len(rows[0])]):
        runs, c = set(), 0
        while c < len(line):
            if line[c] == WALL:
                c0 = c
                while c < len(line) and line[c] == WALL:
                    c += 1
                runs.add((c0, c))
            else:
                c += 1
        for span in list(open_runs):
            if span not in runs:
                out.append((open_runs.pop(span), r, *span))
        for span in runs:
            open_runs.setdefault(span, r)
    return sorted(out)


def _edges(n: int, s: float, thin: bool) -> list[float]:
    """Where the ``n`` cells of a row (or column) begin and end: ``s`` wide each, or with
    ``thin`` 0.2 m on the even ones and ``s`` on the odd ones."""
    if not thin:
        return [i * s for i in range(n + 1)]
    out = [0.0]
    for i in range(n):
        out.append(out[-1] + (WALL_THICKNESS if i % 2 == 0 else s))
    return out


def _corridor(
    n_rows: int, n_cols: int, size: tuple[float, float], least: float, thin: bool
) -> float:
    """The side (m) of an (odd) cell: the largest that fits ``size``, at least ``least``."""
    if not thin:
        return max(least, min(size[0] / n_cols, size[1] / n_rows))
    fit = [
        (span - (n + 1) // 2 * WALL_THICKNESS) / (n // 2)
        for span, n in ((size[0], n_cols), (size[1], n_rows))
    ]
    return max(least, min(fit))


def import_text(
    text: str,
    name: str,
    size: tuple[float, float] = ARENA,
    min_corridor: float = 1.0,
    where: str = "maze text",
    thin: bool = False,
) -> Maze:
    """The ``Maze`` of a DeepMind Lab text maze (see the module's docstring); ``thin``: its
    walls as thin walls (labmaze's layout, odd rows and columns)."""
    rows = parse_grid(text, where)
    if not (all(math.isfinite(v) and v > 0 for v in size) and min_corridor > 0):
        raise MazeError(f"the arena {size} and the corridor width {min_corridor} must be > 0")
    n_rows, n_cols = len(rows), len(rows[0])
    if thin and (n_rows % 2 == 0 or n_cols % 2 == 0 or min(n_rows, n_cols) < 3):
        raise MazeError(
            f"{where}: {n_rows} rows x {n_cols} columns; thin walls need an odd number of each "
            "(labmaze's layout: walls on the even lines, corridors on the odd ones)"
        )
    s = _corridor(n_rows, n_cols, size, min_corridor, thin)
    xe, ye = _edges(n_cols, s, thin), _edges(n_rows, s, thin)
    width, height = xe[-1], ye[-1]

    def centre(r: int, c: int) -> tuple[float, float]:
        if not thin:
            return ((c + 0.5) * s, height - (r + 0.5) * s)
        return ((xe[c] + xe[c + 1]) / 2, height - (ye[r] + ye[r + 1]) / 2)

    cells = [(r, c) for r in range(n_rows) for c in range(n_cols)]
    start = next(rc for rc in cells if rows[rc[0]][rc[1]] == SPAWN)
    prev = _bfs(rows, start)
    goals = [rc for rc in cells if rows[rc[0]][rc[1]] == GOAL and rc in prev]
    if not goals:
        raise MazeError(f"{where}: no goal ('G') can be reached from the spawn point")

    def dist(rc: tuple[int, int]) -> int:
        k = 0
        while prev[rc] is not None:
            rc, k = prev[rc], k + 1  # type: ignore[assignment]
        return k

    goal = max(goals, key=dist)  # the first of the farthest
    way = [goal]
    while prev[way[-1]] is not None:
        way.append(prev[way[-1]])  # type: ignore[arg-type]
    nxt = way[-2] if len(way) > 1 else goal
    (sx, sy), (nx, ny) = centre(*start), centre(*nxt)
    heading = math.atan2(ny - sy, nx - sx) if nxt != start else 0.0
    walls = [
        Wall(xe[c0], height - ye[r1], xe[c1], height - ye[r0])
        for r0, r1, c0, c1 in _wall_boxes(rows)
    ]
    gx, gy = centre(*goal)
    return Maze(
        name=name,
        size=(width, height),
        walls=tuple(walls),
        start=(sx, sy, heading),
        goal=(gx, gy),
        goal_radius=min(GOAL_RADIUS, s / 2),
        see_zone=(gx - s / 2, gy - s / 2, gx + s / 2, gy + s / 2),
    )


def import_file(
    path: str | Path,
    size: tuple[float, float] = ARENA,
    min_corridor: float = 1.0,
    thin: bool = False,
) -> Maze:
    """``import_text`` of a file (its stem names the maze), checked that the robot can drive from
    the start to the goal (``mazegen.reachable``); one-line errors for a missing, oversized,
    binary or malformed file and for a maze the robot cannot cross."""
    p = Path(path)
    try:
        raw = _read_small(p)
    except OSError as e:
        raise MazeError(f"{p}: cannot read the text maze ({e.strerror})") from None
    try:
        text = raw.decode("ascii")
    except UnicodeDecodeError:
        raise MazeError(f"{p}: not a text maze (it holds bytes that are not ASCII)") from None
    name = p.stem
    if not (0 < len(name) <= 100 and name.isprintable()):
        raise MazeError(f"{p}: the file's name must be 1-100 printable characters")
    maze = import_text(text, name, size, min_corridor, str(p), thin)
    if not reachable(maze):
        raise MazeError(f"{path}: the robot cannot drive from the spawn point to the goal")
    return maze
