"""Write the benchmark's rooms-and-corridors family: DeepMind Lab text mazes made by labmaze.

Each maze is ``labmaze.RandomMaze`` with the arguments below and ``random_seed`` = its seed (the
benchmark's reserved block, ``neatnc_mj/studies/suites/suites.toml``). labmaze places one spawn
point and one object in every room; of those, the spawn ``P`` and goal ``G`` farthest apart along
the maze are kept, the others become floor, so each maze's way runs from room to room through the
corridors. The texts are committed, so the suite does not need labmaze (nor its random streams,
which depend on the C++ standard library it was built with) to be the same everywhere:

    python scripts/benchmark_labmaze.py            # rewrites the committed file
    python scripts/benchmark_labmaze.py --check    # says whether labmaze here gives the same

``neatnc benchmark`` imports them as thin walls (``neatnc maze import --thin-walls``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from neatnc_mj.world.mazeimport import _bfs, parse_grid

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "neatnc_mj" / "studies" / "suites" / "labmaze-rooms.txt"
FIRST, COUNT = 111000, 100
ARGS = dict(
    height=11,
    width=15,
    max_rooms=3,
    room_min_size=3,
    room_max_size=5,
    simplify=False,
    spawns_per_room=1,
    objects_per_room=1,
)
"""labmaze.RandomMaze's arguments (besides the seed): 5 x 7 odd cells, three rooms at most."""


def farthest_pair(text: str) -> str:
    """``text`` with only the spawn and the goal farthest apart along the maze (the first such
    pair in reading order)."""
    rows = parse_grid(text)
    cells = [(r, c) for r in range(len(rows)) for c in range(len(rows[0]))]
    spawns = [rc for rc in cells if rows[rc[0]][rc[1]] == "P"]
    goals = [rc for rc in cells if rows[rc[0]][rc[1]] == "G"]
    best: tuple[int, tuple[int, int], tuple[int, int]] | None = None
    for p in spawns:
        prev = _bfs(rows, p)
        for g in goals:
            if g not in prev:
                continue
            k, at = 0, g
            while prev[at] is not None:
                at, k = prev[at], k + 1  # type: ignore[assignment]
            if best is None or k > best[0]:
                best = (k, p, g)
    if best is None:
        raise ValueError("no goal can be reached from a spawn point")
    _, p, g = best
    out = []
    for r, line in enumerate(rows):
        keep = {p: "P", g: "G"}
        out.append(
            "".join(keep.get((r, c), " " if ch in "PG" else ch) for c, ch in enumerate(line))
        )
    return "\n".join(out)


def texts() -> str:
    """The family's file: each maze under a ``# labmaze-rooms@SEED`` line."""
    import labmaze

    parts = []
    for seed in range(FIRST, FIRST + COUNT):
        maze = labmaze.RandomMaze(random_seed=seed, **ARGS)
        parts.append(f"# labmaze-rooms@{seed}\n{farthest_pair(str(maze.entity_layer))}\n")
    return "".join(parts)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--check", action="store_true", help="compare with the committed file only")
    args = p.parse_args()
    text = texts()
    if args.check:
        same = OUT.is_file() and OUT.read_text() == text
        print(f"{OUT}: {'the same' if same else 'differs from what labmaze gives here'}")
        return 0 if same else 1
    OUT.write_text(text)
    print(f"wrote {OUT}: {COUNT} mazes, seeds {FIRST}-{FIRST + COUNT - 1}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
